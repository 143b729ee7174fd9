// libFuzzer target: the VTU reader (planar and hex).
#include "mesh_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rigidsweep::fuzz::read_mesh_bytes(data, size, rigidsweep::MeshFormat::vtu, true);
}

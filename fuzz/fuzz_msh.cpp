// libFuzzer target: the Gmsh MSH reader (planar and hex). One target for MSH 2.2 and 4.1, ASCII
// and binary: the reader picks the variant from $MeshFormat, and the seed corpus holds all four.
#include "mesh_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return rigidsweep::fuzz::read_mesh_bytes(data, size, rigidsweep::MeshFormat::msh, true);
}

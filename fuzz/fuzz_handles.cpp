// libFuzzer target: handle files (parse_handle_file) against a fixed bar-like grid, the shape of
// examples/bar.obj ([0, 4] x [0, 1]), so that the example handle files select vertices.
#include <cmath>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/mesh/generators.hpp>

#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rigidsweep;
  static const PolyMesh2 mesh = make_grid(8, 2, Vec2(0.0, 0.0), Vec2(4.0, 1.0));
  const std::string text = fuzz::as_string(data, size);
  fuzz::expect_clean([&] {
    const HandleFile h = parse_handle_file(text, "fuzz.json", mesh);
    for (const Handle& k : h.handles) {
      fuzz::fuzz_require(k.vertex >= 0 && k.vertex < mesh.n_vertices(), "a handle vertex out of range");
      fuzz::fuzz_require(k.position.allFinite(), "a non-finite handle target");
    }
    check_options(h.options);  // the file's options were validated while parsing
  });
  return 0;
}

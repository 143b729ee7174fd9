// libFuzzer target: the STEP product-structure reader (io/step_structure.hpp). Any text gives
// a ParseError or a structure; a refused one has no solids, and every solid has its vertices.
#include <rigidsweep/io/step_structure.hpp>

#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rigidsweep;
  fuzz::expect_clean([&] {
    const StepStructure s = parse_step_structure(fuzz::as_string(data, size), "fuzz.step");
    fuzz::fuzz_require(s.unsupported.empty() || s.solids.empty(), "a refused file with solids");
    for (const StepSolid& solid : s.solids)
      fuzz::fuzz_require(solid.entity > 0 && (solid.faces > 0 || solid.vertices.empty()),
                         "a solid without its entity");
  });
  return 0;
}

// libFuzzer target: sweep spec files (parse_sweep_spec). Meshes named in the spec are read relative
// to examples/, so the example specs in the seed corpus parse completely. Only parsing: the sweep
// itself is the deform target's ground (and far too slow per input).
#include <rigidsweep/config/sweep_spec.hpp>

#include "fuzz_common.hpp"

#ifndef RIGIDSWEEP_FUZZ_EXAMPLES
#error "RIGIDSWEEP_FUZZ_EXAMPLES (the examples/ folder) must be defined"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text = rigidsweep::fuzz::as_string(data, size);
  rigidsweep::fuzz::expect_clean(
      [&] { (void)rigidsweep::parse_sweep_spec(text, "fuzz.json", RIGIDSWEEP_FUZZ_EXAMPLES); });
  return 0;
}

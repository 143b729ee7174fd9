// Times a 1M-hex sweep: a quad O-grid disk of about 10k nodes projected onto a square and swept
// over 100 layers (issue 3), per stage, with peak memory; and the same with a 90° twist.
//   bench_sweep_million [n_core n_radial layers]
#include <fmt/format.h>
#include <sys/resource.h>

#include <chrono>
#include <cstdlib>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/sweep/sweeper.hpp>

#include "util/peak_memory.hpp"

using namespace rigidsweep;

namespace {
using util::peak_rss_mib;
}  // namespace

int main(int argc, char** argv) {
  OGridOptions g;
  g.n_core = argc > 1 ? std::atoi(argv[1]) : 60;
  g.n_radial = argc > 2 ? std::atoi(argv[2]) : 27;
  const Index layers = argc > 3 ? std::atoi(argv[3]) : 100;
  fmt::print("{:>7} {:>7} {:>6} {:>8} {:>6} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>9} {:>7} {:>9}\n",
             "nodes", "quads", "layers", "hexes", "twist", "match s", "project s", "layers s", "hexes s",
             "check s", "total s", "method", "min SJ", "inv", "peak MiB");
  for (double twist : {0.0, 90.0}) {
    SweepSpec spec;
    spec.source.mesh = make_ogrid_disk(g);
    spec.target.loops = {{Vec2(-0.8, -0.8), Vec2(0.8, -0.8), Vec2(0.8, 0.8), Vec2(-0.8, 0.8)}};
    spec.path.length = 3.0;
    spec.path.layers = layers;
    spec.path.twist_deg = twist;
    const auto t0 = std::chrono::steady_clock::now();
    const SweepResult r = sweep(spec);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    fmt::print(
        "{:>7} {:>7} {:>6} {:>8} {:>6.0f} {:>9.3f} {:>9.3f} {:>8.3f} {:>8.3f} {:>8.3f} {:>8.3f} {:>8} "
        "{:>9.4f} {:>7} {:>9.0f}\n",
        r.source.n_vertices(), r.source.n_faces(), layers, r.mesh.n_hexes(), twist, r.times.correspondence,
        r.times.projection, r.times.layers, r.times.assembly, r.times.check, wall, to_string(r.layers_method),
        r.hexes.min_scaled_jacobian, r.hexes.n_inverted, peak_rss_mib());
    std::fflush(stdout);
  }
}

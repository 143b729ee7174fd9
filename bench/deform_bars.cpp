// Times the deformer on 4:1 triangle bars bent 90° (left end fixed, right end placed rigidly):
// setup (assembly, factorisation, initial guess), time per iteration, iterations, and the bare
// triangular solve pair on the same factor, for both formulations.
//   bench_deform_bars [N ...]     (vertex counts; default 10000 100000 1000000)
#include <fmt/format.h>
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <vector>

#include "bar_case.hpp"
#include "util/peak_memory.hpp"

using namespace rigidsweep;

namespace {

using bar_case::bar_with;
using bar_case::bend;

using util::peak_rss_mib;

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(std::atol(argv[i]));
  if (sizes.empty()) sizes = {10000, 100000, 1000000};
  fmt::print("{:>8} {:>12} {:>9} {:>10} {:>6} {:>10} {:>10} {:>7} {:>8} {:>5} {:>9}\n", "vertices",
             "formulation", "setup s", "iter ms", "iters", "solve ms", "iter/solve", "total s", "conv", "inv",
             "peak MiB");
  for (long n : sizes) {
    const PolyMesh2 bar = bar_with(n);
    const auto handles = bend(bar);
    for (Formulation f : {Formulation::direct, Formulation::local_global}) {
      DeformOptions o;
      o.formulation = f;
      const auto t0 = std::chrono::steady_clock::now();
      const DeformResult r = deform(bar, handles, o);
      const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double per_iter = r.solve_seconds / std::max(r.iterations, 1);
      const double per_solve = r.linear_solve_seconds / std::max(r.linear_solves, 1);
      fmt::print("{:>8} {:>12} {:>9.3f} {:>10.2f} {:>6} {:>10.2f} {:>10.2f} {:>7.2f} {:>8} {:>5} {:>9.0f}\n",
                 bar.n_vertices(), to_string(f), r.setup_seconds, 1e3 * per_iter, r.iterations,
                 1e3 * per_solve, per_iter / per_solve, total, r.converged ? "yes" : "no", r.inverted_count,
                 peak_rss_mib());
      std::fflush(stdout);
    }
  }
}

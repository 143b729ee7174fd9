// Times the drag updates of `rigidsweep serve` through the server's own session class
// (apps/serve_session.hpp) on a 4:1 triangle bar: the handle set is made once (one factorisation),
// then the right end is dragged along the 90° bend in small steps, each update a warm-started,
// bounded solve plus the JSON answer the page gets; finally the release solve to convergence.
//   bench_serve_drag [N [STEPS [ITERATIONS [BUDGET_MS [SETTLE_SOLVERS]]]]]
//   (vertices, default 20000; drag steps, default 60; the drag bounds, default the server's;
//   SETTLE_SOLVERS a comma-separated list of solvers for the release solve, e.g. local-global,newton:
//   the end-group case runs once per solver, side by side; the settle time includes the switch)
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "../apps/serve_session.hpp"
#include "bar_case.hpp"
#include "util/stopwatch.hpp"

using namespace rigidsweep;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return 1e3 * util::seconds_since(t);
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const auto i =
      static_cast<std::size_t>(std::clamp(p * static_cast<double>(v.size() - 1), 0.0, double(v.size() - 1)));
  return v[i];
}

// The right end placed rigidly at the end of the isometric arc bent by `theta` (bar_case::bend at π/2).
std::vector<Vec2> bent_targets(const PolyMesh2& bar, const std::vector<Index>& handles, double theta) {
  std::vector<Vec2> t;
  for (Index v : handles) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 2.0 || theta < 1e-12) {
      t.push_back(p);
      continue;
    }
    const double r = 4.0 / theta;
    const Vec2 c(0.0, 0.5 + r), end = c + r * Vec2(std::sin(theta), -std::cos(theta));
    const Vec2 d = p - Vec2(4, 0.5);
    const Vec2 turned(std::cos(theta) * d.x() - std::sin(theta) * d.y(),
                      std::sin(theta) * d.x() + std::cos(theta) * d.y());
    t.push_back(end + turned);
  }
  return t;
}

double iteration_ms = 0.0, solve_pair_ms = 0.0;  // of the last settle

// The settle's solver (DeformOptions::solver) when given; the drag updates keep the session's.
std::optional<Solver> settle_solver;

void run(const char* label, serve::DeformSession& s, const PolyMesh2& bar, int steps) {
  const std::vector<Index> handles = s.handles();
  std::vector<double> update_ms, json_ms;
  double iterations = 0;
  int inverted = 0;
  const int factor_before = s.factorizations();
  for (int k = 1; k <= steps; ++k) {
    const double theta = std::numbers::pi / 2 * k / steps;
    std::vector<Vec2> t = bent_targets(bar, handles, theta);
    const auto t0 = Clock::now();
    const DeformResult r = s.drag(std::move(t));
    const auto t1 = Clock::now();
    const std::string answer = s.state_text();  // what the server sends back
    json_ms.push_back(ms_since(t1));
    update_ms.push_back(ms_since(t0));
    iterations += r.iterations;
    inverted += r.inverted_count > 0 ? 1 : 0;
    if (answer.empty()) std::abort();
  }
  const int refactored = s.factorizations() - factor_before;
  const auto t0 = Clock::now();
  if (settle_solver) {
    DeformOptions o = s.options();
    o.solver = *settle_solver;
    s.set_options(o);
  }
  const DeformResult settled = s.settle();
  const double settle_ms = ms_since(t0);
  iteration_ms = settled.iterations > 0 ? settled.solve_seconds * 1e3 / settled.iterations : 0.0;
  solve_pair_ms =
      settled.linear_solves > 0 ? settled.linear_solve_seconds * 1e3 / settled.linear_solves : 0.0;
  fmt::print("{:<28} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.2f} {:>7.1f} {:>8} {:>6} {:>9.1f} {:>6} {:>5}\n", label,
             percentile(update_ms, 0.5), percentile(update_ms, 0.9),
             *std::max_element(update_ms.begin(), update_ms.end()), percentile(json_ms, 0.5),
             iterations / steps, inverted, refactored, settle_ms, settled.iterations, settled.inverted_count);
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 20000;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 60;
  const PolyMesh2 bar = bar_case::bar_with(n);
  serve::DragSettings drag;
  if (argc > 3) drag.max_iterations = std::atoi(argv[3]);
  if (argc > 4) drag.budget_seconds = std::atof(argv[4]) * 1e-3;
  fmt::print(
      "bar: {} vertices, {} triangles; drag updates: at most {} iterations, budget {} ms, warm start\n",
      bar.n_vertices(), bar.n_faces(), drag.max_iterations, drag.budget_seconds * 1e3);
  fmt::print("{:<28} {:>8} {:>8} {:>8} {:>8} {:>7} {:>8} {:>6} {:>9} {:>6} {:>5}\n", "case (paper method)",
             "med ms", "p90 ms", "max ms", "json ms", "iters", "inv.upd", "refac", "settle ms", "iters",
             "inv");

  std::vector<std::optional<Solver>> solvers{std::nullopt};
  if (argc > 5) {
    solvers.clear();
    std::string list = argv[5];
    for (std::size_t at = 0; at <= list.size();) {
      const std::size_t comma = std::min(list.find(',', at), list.size());
      solvers.push_back(parse_solver(list.substr(at, comma - at)));
      at = comma + 1;
    }
  }
  // The end groups (what a box selection on each end makes).
  for (const std::optional<Solver>& solver : solvers) {
    settle_solver = solver;
    serve::DeformSession s(bar, "bar");
    s.drag_settings() = drag;
    std::vector<Index> ends;
    for (Index v = 0; v < bar.n_vertices(); ++v) {
      const double x = bar.points[static_cast<std::size_t>(v)].x();
      if (x < 1e-12 || x > 4 - 1e-12) ends.push_back(v);
    }
    const auto t0 = Clock::now();
    s.set_handles(ends);
    fmt::print("  (handle set of {} vertices: {:.1f} ms including the factorisation)\n", ends.size(),
               ms_since(t0));
    run(solver ? fmt::format("end groups 90°, {}", to_string(*solver)).c_str() : "end groups, bend 90°", s,
        bar, steps);
    fmt::print("  (settle: {:.2f} ms per iteration, of which {:.2f} ms one triangular solve pair)\n",
               iteration_ms, solve_pair_ms);
  }
  // Two single-vertex handles, as in the browser test: a corner pinned, the other end's corner dragged.
  {
    serve::DeformSession s(bar, "bar");
    s.drag_settings() = drag;
    Index pinned = 0, moved = 0;
    for (Index v = 0; v < bar.n_vertices(); ++v) {
      const Vec2& p = bar.points[static_cast<std::size_t>(v)];
      if (p.norm() < 1e-12) pinned = v;
      if ((p - Vec2(4, 1)).norm() < 1e-12) moved = v;
    }
    s.set_handles({pinned, moved});
    std::vector<double> update_ms;
    const int factor_before = s.factorizations();
    int iterations = 0, inverted = 0;
    for (int k = 1; k <= steps; ++k) {
      const Vec2 target = Vec2(4, 1) + Vec2(-0.5, 1.5) * (double(k) / steps);
      const auto t0 = Clock::now();
      const DeformResult r = s.drag({Vec2(0, 0), target});
      const std::string answer = s.state_text();
      update_ms.push_back(ms_since(t0));
      iterations += r.iterations;
      inverted += r.inverted_count > 0 ? 1 : 0;
      if (answer.empty()) std::abort();
    }
    const auto t0 = Clock::now();
    const DeformResult settled = s.settle();
    fmt::print("{:<28} {:>8.2f} {:>8.2f} {:>8.2f} {:>8} {:>7.1f} {:>8} {:>6} {:>9.1f} {:>6} {:>5}\n",
               "two vertices, corner drag", percentile(update_ms, 0.5), percentile(update_ms, 0.9),
               *std::max_element(update_ms.begin(), update_ms.end()), "-", double(iterations) / steps,
               inverted, s.factorizations() - factor_before, ms_since(t0), settled.iterations,
               settled.inverted_count);
  }
  fmt::print(
      "med/p90/max ms: one update (solve + JSON answer); refac: factorisations during the drag (0 = kept)\n");
  return 0;
}

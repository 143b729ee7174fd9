// Simplicial against supernodal CHOLMOD factors on the matrices the deformer factorises: the
// Laplacian pattern of a triangulated 4:1 grid (every vertex tied to the ones it shares a
// triangle with), real with two right-hand sides (arap, local/global) and complex Hermitian with
// one (the paper's direct form). Measured, never asserted: the figures behind
// FactorOptions::supernodal_switch (docs/DEFORM.md, docs/BENCHMARKS.md "Factor kinds").
//
//   bench_factor_kinds [VERTICES ...]      (default 100000 300000 1000000)
#include <fmt/format.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <string>
#include <vector>

#include "util/stopwatch.hpp"

using namespace rigidsweep;
using Clock = std::chrono::steady_clock;

namespace {

using util::seconds_since;

/// Lower triangle of the uniform Laplacian of the triangulated bar (alternating diagonals, as
/// bench_speed_vs_cgal's) plus 1e-3 on the diagonal: the pattern of the deformer's systems for
/// the bend; complex: Hermitian edge values.
template <class Scalar>
Eigen::SparseMatrix<Scalar> grid_matrix(long vertices) {
  const auto ny = static_cast<Index>(
      std::max(1.0, std::round((std::sqrt(4.0 * static_cast<double>(vertices)) - 1.0) / 4.0)));
  const PolyMesh2 m = split_quads(make_grid(4 * ny, ny, Vec2(0, 0), Vec2(4, 1)), DiagonalRule::alternate);
  // The bar's two ends are the handles of the bend: eliminated, as in the deformer's systems
  // (AMD's fill moves by 45 % between the strip with and without its end columns).
  std::vector<Index> id(static_cast<std::size_t>(m.n_vertices()), -1);
  Index n = 0;
  for (Index v = 0; v < m.n_vertices(); ++v) {
    const double x = m.points[static_cast<std::size_t>(v)].x();
    if (x > 1e-12 && x < 4.0 - 1e-12) id[static_cast<std::size_t>(v)] = n++;
  }
  std::vector<std::pair<Index, Index>> edges;
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const Index a = id[static_cast<std::size_t>(f[k])], b = id[static_cast<std::size_t>(f.next(k))];
      if (a >= 0 && b >= 0) edges.emplace_back(std::max(a, b), std::min(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<Eigen::Triplet<Scalar>> t;
  std::vector<double> diag(static_cast<std::size_t>(n), 1e-3);
  for (auto [r, c] : edges) {
    Scalar v = -1.0;
    if constexpr (!std::is_same_v<Scalar, double>) v = Scalar(-0.9, 0.3);
    t.emplace_back(r, c, v);
    diag[static_cast<std::size_t>(r)] += 1.0;
    diag[static_cast<std::size_t>(c)] += 1.0;
  }
  for (Index v = 0; v < n; ++v) t.emplace_back(v, v, diag[static_cast<std::size_t>(v)]);
  Eigen::SparseMatrix<Scalar> L(n, n);
  L.setFromTriplets(t.begin(), t.end());
  L.makeCompressed();
  return L;
}

struct Row {
  double factor_s = 0, solve_ms = 0, lnz = 0;
  bool super = false;
};

template <class Scalar>
Row measure(const Eigen::SparseMatrix<Scalar>& A, FactorKind kind) {
  FactorOptions o;
  o.kind = kind;
  SparseFactor f(o);
  Row r;
  const auto t0 = Clock::now();
  f.factorize(A);
  r.factor_s = seconds_since(t0);
  r.super = f.is_supernodal();
  r.lnz = f.factor_nonzeros();
  const auto n = static_cast<std::size_t>(A.rows());
  std::vector<Complex> b(n), x(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = Complex(std::sin(0.01 * static_cast<double>(i)), 1.0);
  f.solve(b, x);  // the first solve touches the workspaces
  std::vector<double> times;
  for (int k = 0; k < 5; ++k) {
    const auto t1 = Clock::now();
    f.solve(b, x);
    times.push_back(1e3 * seconds_since(t1));
  }
  std::sort(times.begin(), times.end());
  r.solve_ms = times[2];
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes;
  for (int i = 1; i < argc; ++i) {
    char* end = nullptr;
    const long v = std::strtol(argv[i], &end, 10);
    if (!end || *end != '\0' || v < 100) {
      fmt::print(stderr,
                 "bench_factor_kinds: '{}' is not a vertex count (≥ 100)\nusage: bench_factor_kinds "
                 "[VERTICES ...]\n",
                 argv[i]);
      return 1;
    }
    sizes.push_back(v);
  }
  if (sizes.empty()) sizes = {100000, 300000, 1000000};
  fmt::print(
      "| vertices | matrix | kind | supernodal | entries of L | factor s | solve ms (median of 5) | factor + "
      "25 solves s |\n");
  fmt::print("|---|---|---|---|---|---|---|---|\n");
  for (long n : sizes) {
    const auto real = grid_matrix<double>(n);
    const auto cplx = grid_matrix<Complex>(n);
    for (FactorKind kind : {FactorKind::simplicial, FactorKind::supernodal, FactorKind::automatic}) {
      const char* name = kind == FactorKind::simplicial   ? "simplicial"
                         : kind == FactorKind::supernodal ? "supernodal"
                                                          : "automatic";
      const Row r = measure(real, kind);
      fmt::print("| {} | real, 2 rhs | {} | {} | {:.3g} | {:.3f} | {:.2f} | {:.2f} |\n", real.rows(), name,
                 r.super ? "yes" : "no", r.lnz, r.factor_s, r.solve_ms, r.factor_s + 25e-3 * r.solve_ms);
      const Row c = measure(cplx, kind);
      fmt::print("| {} | complex, 1 rhs | {} | {} | {:.3g} | {:.3f} | {:.2f} | {:.2f} |\n", cplx.rows(), name,
                 c.super ? "yes" : "no", c.lnz, c.factor_s, c.solve_ms, c.factor_s + 25e-3 * c.solve_ms);
    }
  }
  return 0;
}

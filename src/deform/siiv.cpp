#include "siiv.hpp"

#include <cmath>

#include "complex_math.hpp"
#include "parallel.hpp"
#include "util/index.hpp"

namespace rigidsweep::detail {
namespace {
using util::sz;
}  // namespace

void SiivTerm::build(const PolyMesh2& mesh, std::span<const Complex> s, bool quad_diagonals) {
  corners_.clear();
  corners_.reserve(mesh.faces.size() * (quad_diagonals ? 6 : 4));
  auto add = [&](Index v, Index a, Index b) {
    const Complex ea = s[sz(a)] - s[sz(v)];
    const Complex eb = s[sz(b)] - s[sz(v)];
    const double w = 1.0;
    corners_.push_back(SiivCorner{v, a, b, eb / ea, w, ea, eb, w * (norm2(ea) + norm2(eb)) / norm2(ea)});
  };
  for (const Face& f : mesh.faces) {
    for (int k = 0; k < f.size(); ++k) {
      add(f[k], f.next(k), f.prev(k));
      if (quad_diagonals && f.size() == 4) add(f[k], f.next(k), f.next(k, 2));
    }
  }
}

void SiivTerm::add_direct(HermitianAccumulator& acc, double scale) const {
  for (const SiivCorner& q : corners_) {
    const Index idx[3] = {q.b, q.a, q.v};
    const Complex k[3] = {1.0, -q.c, q.c - 1.0};
    for (int p = 0; p < 3; ++p)
      for (int r = 0; r < 3; ++r) acc.add(idx[p], idx[r], scale * q.weight * std::conj(k[p]) * k[r]);
  }
}

void SiivTerm::add_local_global(HermitianAccumulator& acc, double scale) const {
  for (const SiivCorner& q : corners_) {
    const double w = scale * q.lg_weight;
    acc.add_edge(q.v, q.a, w);
    acc.add_edge(q.v, q.b, w);
  }
}

double SiivTerm::energy(std::span<const Complex> z) const {
  return parallel_chunk_sum(corners_.size(), [&](std::size_t i) {
    const SiivCorner& q = corners_[i];
    const Complex zv = z[sz(q.v)];
    return q.weight * norm2((z[sz(q.b)] - zv) - q.c * (z[sz(q.a)] - zv));
  });
}

double SiivTerm::fit_similarities(std::span<const Complex> z, HugeVector<Complex>& S) const {
  S.resize(corners_.size());
  return parallel_chunk_sum(corners_.size(), [&](std::size_t i) {
    const SiivCorner& q = corners_[i];
    const Complex zv = z[sz(q.v)];
    const Complex p = z[sz(q.a)] - zv, r = z[sz(q.b)] - zv;
    const double den = norm2(q.ea) + norm2(q.eb);
    const Complex s = (std::conj(q.ea) * p + std::conj(q.eb) * r) / den;
    S[i] = s;
    return q.lg_weight * (norm2(p - s * q.ea) + norm2(r - s * q.eb));
  });
}

void SiivTerm::add_local_global_rhs(std::span<const Complex> S, std::span<Complex> rhs, double scale) const {
  for (std::size_t i = 0; i < corners_.size(); ++i) {
    const SiivCorner& q = corners_[i];
    const double w = scale * q.lg_weight;
    const Complex ga = w * S[i] * q.ea, gb = w * S[i] * q.eb;
    rhs[sz(q.a)] += ga;
    rhs[sz(q.b)] += gb;
    rhs[sz(q.v)] -= ga + gb;
  }
}

}  // namespace rigidsweep::detail

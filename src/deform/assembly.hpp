#pragma once
// Scatter assembly of the deformation quadrics on a fixed pattern: every term of E_SIIV and E_EL
// couples vertices of one face, so the lower triangle of "all vertex pairs that share a face" holds
// every system. Adding into it replaces millions of triplets (and their sort) by a few slot lookups
// per entry. Internal to src/deform.
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <vector>

#include "huge_pages.hpp"

namespace rigidsweep::detail {

/// Lower-triangular compressed-column pattern: column c lists the rows r ≥ c (diagonal first) of
/// the vertices that share a face with c.
class FacePattern {
public:
  void build(const PolyMesh2& mesh);
  Index size() const noexcept { return n_; }
  std::size_t nonzeros() const noexcept { return inner_.size(); }
  const HugeVector<int>& outer() const noexcept { return outer_; }
  const HugeVector<int>& inner() const noexcept { return inner_; }
  /// Position of (r, c), r ≥ c, in inner(); −1 if the pair shares no face.
  int slot(Index r, Index c) const noexcept {
    for (int k = outer_[static_cast<std::size_t>(c)]; k < outer_[static_cast<std::size_t>(c) + 1]; ++k)
      if (inner_[static_cast<std::size_t>(k)] == r) return k;
    return -1;
  }

private:
  Index n_ = 0;
  HugeVector<int> outer_, inner_;
};

/// Values of a Hermitian matrix on a FacePattern. add(i, j, v) takes the entries of the full
/// matrix and keeps those of the lower triangle (i ≥ j), so terms emit both (i, j) and (j, i).
class HermitianAccumulator {
public:
  explicit HermitianAccumulator(const FacePattern& p) : pattern_(&p), values_(p.nonzeros(), Complex(0.0)) {}
  void add(Index i, Index j, Complex v) noexcept {
    if (i < j) return;
    values_[static_cast<std::size_t>(pattern_->slot(i, j))] += v;
  }
  /// Adds w to (i, i) and (j, j) and −w to (i, j), (j, i): one weighted edge of a Laplacian.
  void add_edge(Index i, Index j, double w) noexcept {
    add_diagonal(i, w);
    add_diagonal(j, w);
    const Index r = i > j ? i : j, c = i > j ? j : i;
    values_[static_cast<std::size_t>(pattern_->slot(r, c))] -= w;
  }
  void add_diagonal(Index i, Complex v) noexcept {
    values_[static_cast<std::size_t>(pattern_->outer()[static_cast<std::size_t>(i)])] += v;
  }
  const FacePattern& pattern() const noexcept { return *pattern_; }
  const HugeVector<Complex>& values() const noexcept { return values_; }

private:
  const FacePattern* pattern_;
  HugeVector<Complex> values_;
};

}  // namespace rigidsweep::detail

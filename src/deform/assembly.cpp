#include "assembly.hpp"

#include <algorithm>

namespace rigidsweep::detail {

void FacePattern::build(const PolyMesh2& mesh) {
  // Bucketed by column (a counting sort), then each column's few rows sorted and deduplicated:
  // linear in the faces, where one sort of all (column, row) keys dominated the setup of large
  // meshes.
  n_ = mesh.n_vertices();
  const auto n = static_cast<std::size_t>(n_);
  HugeVector<int> count(n + 1, 0);
  auto for_pairs = [&](auto&& emit) {
    for (const Face& f : mesh.faces) {
      const int k = f.size();
      for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b)
          if (f[a] > f[b]) emit(static_cast<std::size_t>(f[b]), static_cast<int>(f[a]));
    }
  };
  for (std::size_t c = 0; c < n; ++c) count[c + 1] = 1;  // the diagonal
  for_pairs([&](std::size_t c, int) { ++count[c + 1]; });
  for (std::size_t c = 0; c < n; ++c) count[c + 1] += count[c];
  HugeVector<int> rows(static_cast<std::size_t>(count[n]));
  HugeVector<int> at(count.begin(), count.end() - 1);
  for (std::size_t c = 0; c < n; ++c) rows[static_cast<std::size_t>(at[c]++)] = static_cast<int>(c);
  for_pairs([&](std::size_t c, int r) { rows[static_cast<std::size_t>(at[c]++)] = r; });
  outer_.assign(n + 1, 0);
  inner_.clear();
  inner_.reserve(rows.size());
  for (std::size_t c = 0; c < n; ++c) {
    const auto lo = rows.begin() + count[c], hi = rows.begin() + count[c + 1];
    std::sort(lo, hi);  // the diagonal (row c, the smallest) comes first
    inner_.insert(inner_.end(), lo, std::unique(lo, hi));
    outer_[c + 1] = static_cast<int>(inner_.size());
  }
}

}  // namespace rigidsweep::detail

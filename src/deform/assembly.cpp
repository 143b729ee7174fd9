#include "assembly.hpp"

#include <algorithm>
#include <cstdint>

namespace rigidsweep::detail {

void FacePattern::build(const PolyMesh2& mesh) {
  n_ = mesh.n_vertices();
  std::vector<std::uint64_t> keys;  // (column << 32) | row
  keys.reserve(mesh.faces.size() * 10 + static_cast<std::size_t>(n_));
  for (Index v = 0; v < n_; ++v) keys.push_back((std::uint64_t(std::uint32_t(v)) << 32) | std::uint32_t(v));
  for (const Face& f : mesh.faces) {
    const int k = f.size();
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b)
        if (f[a] > f[b]) keys.push_back((std::uint64_t(std::uint32_t(f[b])) << 32) | std::uint32_t(f[a]));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  outer_.assign(static_cast<std::size_t>(n_) + 1, 0);
  inner_.resize(keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    ++outer_[static_cast<std::size_t>(keys[k] >> 32) + 1];
    inner_[k] = static_cast<int>(keys[k] & 0xffffffffu);
  }
  for (std::size_t c = 0; c < static_cast<std::size_t>(n_); ++c) outer_[c + 1] += outer_[c];
}

}  // namespace rigidsweep::detail

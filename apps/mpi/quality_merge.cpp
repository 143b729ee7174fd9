// Merging the quality reports of parts (apps/mpi/quality_merge.hpp).
#include "quality_merge.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace rigidsweep::mpi {
namespace {

Index global_id(Index local, std::span<const std::int64_t> global_hex) {
  return local >= 0 && static_cast<std::size_t>(local) < global_hex.size()
             ? static_cast<Index>(global_hex[static_cast<std::size_t>(local)])
             : local;
}

void globalize(MetricStats& s, std::span<const std::int64_t> global_hex) {
  s.argmin = global_id(s.argmin, global_hex);
  s.argmax = global_id(s.argmax, global_hex);
}

/// Folds `b` into `a` (both over disjoint elements); `sum` carries a's weighted sum of values.
void merge_stats(MetricStats& a, double& sum, const MetricStats& b) {
  if (b.count == 0) return;
  if (a.count == 0 || b.min < a.min || (b.min == a.min && b.argmin < a.argmin)) {
    a.min = b.min;
    a.argmin = b.argmin;
  }
  if (a.count == 0 || b.max > a.max || (b.max == a.max && b.argmax < a.argmax)) {
    a.max = b.max;
    a.argmax = b.argmax;
  }
  sum += b.mean * static_cast<double>(b.count);
  a.count += b.count;
  a.mean = sum / static_cast<double>(a.count);
}

}  // namespace

std::vector<Index> globalize_quality(QualityReport& r, std::span<const std::int64_t> global_hex,
                                     std::span<const Index> block) {
  for (Metric m : all_metrics) globalize(r.stats(m), global_hex);
  std::vector<Index> worst_block;
  for (WorstElement& w : r.worst) {
    worst_block.push_back(block.empty() || w.id < 0 ? 0 : block[static_cast<std::size_t>(w.id)]);
    w.id = global_id(w.id, global_hex);
    w.tag = static_cast<std::int64_t>(w.id) + 1;
  }
  for (LayerSummary& l : r.layers) l.worst = global_id(l.worst, global_hex);
  globalize(r.curved.ratio, global_hex);
  for (Index& h : r.curved.nonpositive) h = global_id(h, global_hex);
  return worst_block;
}

QualityReport merge_quality(std::span<const QualityReport> parts, std::span<const std::vector<Index>> blocks,
                            int worst_count, std::vector<Index>& worst_block) {
  QualityReport out;
  if (parts.empty()) return out;
  out.histogram = parts.front().histogram;
  std::fill(out.histogram.counts.begin(), out.histogram.counts.end(), 0);
  out.below = parts.front().below;
  for (ThresholdCount& t : out.below) t.count = 0;
  std::array<double, all_metrics.size()> sums{};
  double ratio_sum = 0.0;
  struct Worst {
    WorstElement w;
    Index block;
  };
  std::vector<Worst> worst;
  struct LayerAcc {
    LayerSummary s;
    double sum = 0.0;
  };
  std::map<Index, LayerAcc> layers;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const QualityReport& r = parts[p];
    out.n_elements += r.n_elements;
    out.n_hexes += r.n_hexes;
    out.n_quads += r.n_quads;
    out.n_triangles += r.n_triangles;
    for (std::size_t k = 0; k < all_metrics.size(); ++k)
      merge_stats(out.stats(all_metrics[k]), sums[k], r.stats(all_metrics[k]));
    for (std::size_t b = 0; b < out.histogram.counts.size() && b < r.histogram.counts.size(); ++b)
      out.histogram.counts[b] += r.histogram.counts[b];
    out.n_inverted += r.n_inverted;
    for (std::size_t t = 0; t < out.below.size() && t < r.below.size(); ++t)
      out.below[t].count += r.below[t].count;
    for (std::size_t k = 0; k < r.worst.size(); ++k)
      worst.push_back({r.worst[k], k < blocks[p].size() ? blocks[p][k] : 0});
    for (const LayerSummary& l : r.layers) {
      if (l.n_elements == 0) continue;
      auto [it, fresh] = layers.try_emplace(l.layer);
      LayerSummary& s = it->second.s;
      if (fresh || l.min_scaled_jacobian < s.min_scaled_jacobian ||
          (l.min_scaled_jacobian == s.min_scaled_jacobian && l.worst < s.worst)) {
        s.min_scaled_jacobian = l.min_scaled_jacobian;
        s.worst = l.worst;
      }
      s.layer = l.layer;
      s.n_elements += l.n_elements;
      s.n_inverted += l.n_inverted;
      it->second.sum += l.mean_scaled_jacobian * static_cast<double>(l.n_elements);
    }
    const CurvedSummary& c = r.curved;
    if (c.nodes_per_hex != 8) out.curved.nodes_per_hex = c.nodes_per_hex;
    merge_stats(out.curved.ratio, ratio_sum, c.ratio);
    out.curved.n_nonpositive += c.n_nonpositive;
    out.curved.nonpositive.insert(out.curved.nonpositive.end(), c.nonpositive.begin(), c.nonpositive.end());
  }
  // hex_quality_report()'s order: ascending (value, id), the first worst_count.
  std::sort(worst.begin(), worst.end(), [](const Worst& a, const Worst& b) {
    return a.w.scaled_jacobian < b.w.scaled_jacobian ||
           (a.w.scaled_jacobian == b.w.scaled_jacobian && a.w.id < b.w.id);
  });
  if (worst.size() > static_cast<std::size_t>(std::max(worst_count, 0)))
    worst.resize(static_cast<std::size_t>(std::max(worst_count, 0)));
  worst_block.clear();
  for (const Worst& w : worst) {
    out.worst.push_back(w.w);
    worst_block.push_back(w.block);
  }
  for (auto& [layer, a] : layers) {
    a.s.mean_scaled_jacobian = a.sum / static_cast<double>(a.s.n_elements);
    out.layers.push_back(a.s);
  }
  // Each part lists its first 100 (ascending): the first 100 of all are among them.
  std::vector<Index>& np = out.curved.nonpositive;
  std::sort(np.begin(), np.end());
  if (np.size() > 100) np.resize(100);
  return out;
}

}  // namespace rigidsweep::mpi

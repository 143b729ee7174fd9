#pragma once
// Private to rigidsweep_quality: accumulates per-element metrics into a QualityReport in one pass
// (statistics, histogram, thresholds, per-layer summaries and a bounded heap of the worst
// elements), so a million-element report needs no per-element storage.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/report.hpp>
#include <type_traits>
#include <utility>
#include <vector>

namespace rigidsweep::detail {

inline void validate_options(const QualityOptions& o) {
  if (o.histogram_bins < 1)
    throw InvalidInputError(fmt::format("histogram_bins must be at least 1, got {}.", o.histogram_bins));
  if (!std::isfinite(o.histogram_min) || !std::isfinite(o.histogram_max) ||
      !(o.histogram_min < o.histogram_max))
    throw InvalidInputError(fmt::format("The histogram range [{}, {}] must be finite and non-empty.",
                                        o.histogram_min, o.histogram_max));
  if (o.worst_count < 0)
    throw InvalidInputError(fmt::format("worst_count must not be negative, got {}.", o.worst_count));
  for (double t : o.thresholds)
    if (!std::isfinite(t)) throw InvalidInputError("Quality thresholds must be finite numbers.");
}

class ReportBuilder {
public:
  /// track_layers: the caller passes each element's layer and wants QualityReport::layers.
  ReportBuilder(const QualityOptions& options, std::size_t n_elements, bool track_layers)
      : opt_(options), track_layers_(track_layers) {
    validate_options(options);
    r_.n_elements = n_elements;
    r_.histogram.lo = options.histogram_min;
    r_.histogram.hi = options.histogram_max;
    r_.histogram.counts.assign(static_cast<std::size_t>(options.histogram_bins), 0);
    for (double t : options.thresholds) r_.below.push_back({t, 0});
    if (options.keep_elements) r_.elements.reserve(n_elements);
    heap_.reserve(std::min(static_cast<std::size_t>(options.worst_count), n_elements) + 1);
  }

  /// Adds the next element (ids are assigned 0, 1, 2, ... in call order). `centroid()`, if given,
  /// is asked when the element joins the worst ones (a streamed mesh keeps no nodes for finish()).
  template <class CentroidFn = std::nullptr_t>
  void add(ElementType type, const ElementMetrics& m, int sample, Index layer,
           CentroidFn&& centroid = nullptr) {
    const Index id = next_++;
    switch (type) {
      case ElementType::hex:
        ++r_.n_hexes;
        break;
      case ElementType::quad:
        ++r_.n_quads;
        break;
      case ElementType::triangle:
        ++r_.n_triangles;
        break;
    }
    for (std::size_t k = 0; k < all_metrics.size(); ++k) acc_[k].add(m.get(all_metrics[k]), id);

    const double sj = m.scaled_jacobian;
    if (sj <= 0.0) ++r_.n_inverted;
    for (ThresholdCount& t : r_.below)
      if (sj < t.threshold) ++t.count;
    ++r_.histogram.counts[bin_of(sj)];

    if (track_layers_) {
      LayerAcc& a = layer_acc(layer);
      LayerSummary& s = a.summary;
      if (s.n_elements == 0 || sj < s.min_scaled_jacobian) {
        s.min_scaled_jacobian = sj;
        s.worst = id;
      }
      ++s.n_elements;
      a.sum += sj;
      if (sj <= 0.0) ++s.n_inverted;
    }

    const std::size_t k = static_cast<std::size_t>(opt_.worst_count);
    Candidate candidate{sj, id, sample, layer, Vec3::Zero(), false};
    // Keep the k smallest (value, id): a newcomer must sort before the largest one kept.
    if (k > 0 && (heap_.size() < k || worse_last(candidate, heap_.front()))) {
      if constexpr (!std::is_same_v<std::decay_t<CentroidFn>, std::nullptr_t>) {
        candidate.centroid = centroid();
        candidate.has_centroid = true;
      }
      heap_.push_back(candidate);
      std::push_heap(heap_.begin(), heap_.end(), worse_last);
      if (heap_.size() > k) {
        std::pop_heap(heap_.begin(), heap_.end(), worse_last);
        heap_.pop_back();
      }
    }
    if (opt_.keep_elements) r_.elements.push_back(m);
  }

  /// centroid(id) -> Vec3 and tag(id) -> std::int64_t are asked for the worst elements only.
  template <class CentroidFn, class TagFn>
  QualityReport finish(CentroidFn&& centroid, TagFn&& tag) && {
    for (std::size_t k = 0; k < all_metrics.size(); ++k) acc_[k].store(r_.stats(all_metrics[k]));
    std::sort_heap(heap_.begin(), heap_.end(), worse_last);  // ascending (value, id)
    for (const Candidate& c : heap_) {
      WorstElement w;
      w.id = c.id;
      w.tag = tag(c.id);
      w.layer = c.layer;
      w.centroid = c.has_centroid ? c.centroid : Vec3(centroid(c.id));
      w.scaled_jacobian = c.value;
      w.sample = c.sample;
      r_.worst.push_back(w);
    }
    for (auto& [layer, a] : layers_) {
      a.summary.mean_scaled_jacobian = a.sum / static_cast<double>(a.summary.n_elements);
      r_.layers.push_back(a.summary);
    }
    return std::move(r_);
  }

private:
  struct Accumulator {
    std::size_t count = 0;
    double sum = 0.0;
    double min = 0.0;
    double max = 0.0;
    Index argmin = -1;
    Index argmax = -1;

    void add(double v, Index id) {
      if (std::isnan(v)) return;  // metric not defined for this element (triangle skew)
      if (count == 0 || v < min) {
        min = v;
        argmin = id;
      }
      if (count == 0 || v > max) {
        max = v;
        argmax = id;
      }
      sum += v;
      ++count;
    }
    void store(MetricStats& s) const {
      s.count = count;
      if (count == 0) return;
      s.min = min;
      s.max = max;
      s.mean = sum / static_cast<double>(count);
      s.argmin = argmin;
      s.argmax = argmax;
    }
  };

  struct Candidate {
    double value;
    Index id;
    int sample;
    Index layer;
    Vec3 centroid;
    bool has_centroid;
  };
  // Max-heap on (value, id): the top is the best of the kept candidates, dropped first.
  static bool worse_last(const Candidate& a, const Candidate& b) {
    return a.value < b.value || (a.value == b.value && a.id < b.id);
  }

  std::size_t bin_of(double v) const {
    const Histogram& h = r_.histogram;
    const std::size_t nb = h.counts.size();
    const double t = std::floor((v - h.lo) / (h.hi - h.lo) * static_cast<double>(nb));
    std::size_t b = t <= 0.0 ? 0 : std::min(static_cast<std::size_t>(t), nb - 1);
    // Make the bin agree exactly with Histogram::edge() despite rounding in the division.
    while (b > 0 && v < h.edge(b)) --b;
    while (b + 1 < nb && v >= h.edge(b + 1)) ++b;
    return b;
  }

  struct LayerAcc {
    LayerSummary summary;
    double sum = 0.0;
  };
  // Sweep meshes list hexes layer by layer: remember the last layer to skip most map lookups.
  LayerAcc& layer_acc(Index layer) {
    if (last_layer_ != layers_.end() && last_layer_->first == layer) return last_layer_->second;
    last_layer_ = layers_.try_emplace(layer).first;
    last_layer_->second.summary.layer = layer;
    return last_layer_->second;
  }

  const QualityOptions& opt_;
  bool track_layers_;
  QualityReport r_;
  std::array<Accumulator, all_metrics.size()> acc_{};
  std::vector<Candidate> heap_;
  std::map<Index, LayerAcc> layers_;
  std::map<Index, LayerAcc>::iterator last_layer_ = layers_.end();
  Index next_ = 0;
};

}  // namespace rigidsweep::detail

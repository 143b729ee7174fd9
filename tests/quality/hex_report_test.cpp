// hex_quality_report(): statistics, histogram, thresholds, worst elements, layers, errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/hex_quality.hpp>

#include "fixtures.hpp"

namespace rigidsweep {
namespace {

/// A perturbed 5x4x3 grid with hex 7 mirrored (top read as bottom) and hex 30 slightly squashed.
HexMesh mixed_quality_mesh() {
  HexMesh m = test::hex_grid(5, 4, 3, 1.0);
  test::perturb(m, 0.2, 42);
  Hex& h = m.hexes[7];
  h = Hex{h[4], h[5], h[6], h[7], h[0], h[1], h[2], h[3]};
  return m;
}

TEST(HexReport, UnitGridIsPerfect) {
  const HexMesh m = test::hex_grid(3, 3, 3);
  const QualityReport r = hex_quality_report(m);
  EXPECT_EQ(r.n_elements, 27u);
  EXPECT_EQ(r.n_hexes, 27u);
  EXPECT_EQ(r.n_inverted, 0u);
  EXPECT_DOUBLE_EQ(r.scaled_jacobian.min, 1.0);
  EXPECT_DOUBLE_EQ(r.scaled_jacobian.mean, 1.0);
  EXPECT_DOUBLE_EQ(r.shape.min, 1.0);
  EXPECT_DOUBLE_EQ(r.condition.max, 1.0);
  EXPECT_DOUBLE_EQ(r.skew.max, 0.0);
  EXPECT_DOUBLE_EQ(r.edge_ratio.max, 1.0);
  ASSERT_EQ(r.histogram.counts.size(), 10u);
  EXPECT_EQ(r.histogram.counts.back(), 27u);  // SJ = 1 lands in the closed last bin
  for (const ThresholdCount& t : r.below) EXPECT_EQ(t.count, 0u);
  ASSERT_EQ(r.layers.size(), 3u);
  for (const LayerSummary& l : r.layers) {
    EXPECT_EQ(l.n_elements, 9u);
    EXPECT_DOUBLE_EQ(l.min_scaled_jacobian, 1.0);
  }
}

TEST(HexReport, StatisticsMatchPerElementMetrics) {
  const HexMesh m = mixed_quality_mesh();
  const QualityReport r = hex_quality_report(m);
  const auto all = hex_metrics(m);
  ASSERT_EQ(all.size(), m.hexes.size());
  for (Metric k : all_metrics) {
    std::vector<double> v;
    for (const ElementMetrics& e : all) v.push_back(e.get(k));
    const MetricStats& s = r.stats(k);
    EXPECT_EQ(s.count, v.size()) << metric_name(k);
    const auto mn = std::min_element(v.begin(), v.end());
    const auto mx = std::max_element(v.begin(), v.end());
    EXPECT_EQ(s.min, *mn) << metric_name(k);
    EXPECT_EQ(s.max, *mx) << metric_name(k);
    EXPECT_EQ(s.argmin, mn - v.begin()) << metric_name(k);
    EXPECT_EQ(s.argmax, mx - v.begin()) << metric_name(k);
    EXPECT_NEAR(s.mean, std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size()),
                1e-12 * std::max(1.0, std::abs(s.mean)))
        << metric_name(k);
  }
}

TEST(HexReport, InvertedHexIsCountedAndListedFirst) {
  const HexMesh m = mixed_quality_mesh();
  const QualityReport r = hex_quality_report(m);
  EXPECT_EQ(r.n_inverted, 1u);
  EXPECT_TRUE(r.has_inverted());
  ASSERT_FALSE(r.worst.empty());
  const WorstElement& w = r.worst.front();
  EXPECT_EQ(w.id, 7);
  EXPECT_EQ(w.tag, 8);
  EXPECT_LT(w.scaled_jacobian, 0.0);
  EXPECT_EQ(w.layer, m.layer[7]);
  Vec3 c = Vec3::Zero();
  for (Index v : m.hexes[7]) c += m.nodes[static_cast<std::size_t>(v)];
  EXPECT_NEAR((w.centroid - c / 8.0).norm(), 0.0, 1e-14);
  // The sample named is the one that attains the minimum.
  const auto s = hex_scaled_jacobian_samples(hex_corners(m, 7));
  ASSERT_GE(w.sample, 0);
  ASSERT_LE(w.sample, 8);
  EXPECT_EQ(s[static_cast<std::size_t>(w.sample)], w.scaled_jacobian);
  EXPECT_EQ(r.scaled_jacobian.argmin, 7);
  for (const ThresholdCount& t : r.below) EXPECT_GE(t.count, 1u);
}

TEST(HexReport, HistogramCountsEveryElementInItsBin) {
  const HexMesh m = mixed_quality_mesh();
  const auto sj = hex_scaled_jacobians(m);
  for (int bins : {1, 7, 10, 40}) {
    QualityOptions o;
    o.histogram_bins = bins;
    const QualityReport r = hex_quality_report(m, o);
    const Histogram& h = r.histogram;
    ASSERT_EQ(h.counts.size(), static_cast<std::size_t>(bins));
    EXPECT_EQ(std::accumulate(h.counts.begin(), h.counts.end(), std::size_t{0}), m.hexes.size());
    for (std::size_t b = 0; b < h.counts.size(); ++b) {
      const bool first = b == 0, last = b + 1 == h.counts.size();
      const auto in_bin = [&](double v) { return (first || v >= h.edge(b)) && (last || v < h.edge(b + 1)); };
      EXPECT_EQ(h.counts[b], static_cast<std::size_t>(std::count_if(sj.begin(), sj.end(), in_bin)))
          << bins << " bins, bin " << b;
    }
  }
}

TEST(HexReport, HistogramBinEdgesAreExact) {
  // Sheared boxes whose SJ = s / sqrt(c^2 + s^2) sits on (or within rounding of) interior bin
  // edges of the default histogram, plus SJ = -1 and 1 at the ends: the bin must agree with edge().
  HexMesh m;
  auto add = [&](const std::array<Vec3, 8>& p) {
    Hex h;
    for (std::size_t i = 0; i < 8; ++i) {
      h[i] = m.n_nodes();
      m.nodes.push_back(p[i]);
    }
    m.hexes.push_back(h);
  };
  for (double sj : {0.2, 0.4, 0.6, 0.8}) {
    Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
    a.col(2) = Vec3(std::sqrt(1 - sj * sj), 0, sj);
    add(test::affine_hex(a, Vec3::Zero()));
  }
  add(test::unit_cube());
  const auto& c = test::unit_cube();
  add({c[4], c[5], c[6], c[7], c[0], c[1], c[2], c[3]});  // SJ = -1
  const auto sj = hex_scaled_jacobians(m);
  EXPECT_DOUBLE_EQ(sj[4], 1.0);
  EXPECT_DOUBLE_EQ(sj[5], -1.0);
  const QualityReport r = hex_quality_report(m);
  const Histogram& h = r.histogram;
  EXPECT_DOUBLE_EQ(h.edge(0), -1.0);
  EXPECT_DOUBLE_EQ(h.edge(10), 1.0);
  EXPECT_EQ(h.counts.front(), 1u);
  for (std::size_t b = 0; b < h.counts.size(); ++b) {
    std::size_t n = 0;
    for (double v : sj) n += (b == 0 || v >= h.edge(b)) && (b + 1 == h.counts.size() || v < h.edge(b + 1));
    EXPECT_EQ(h.counts[b], n) << "bin " << b;
  }
}

TEST(HexReport, WorstElementsAreTheKSmallestInOrder) {
  HexMesh m = test::hex_grid(6, 5, 4, 0.5);
  test::perturb(m, 0.12, 17);
  const auto sj = hex_scaled_jacobians(m);
  for (int k : {0, 1, 5, 1000}) {
    QualityOptions o;
    o.worst_count = k;
    const QualityReport r = hex_quality_report(m, o);
    const std::size_t expect_n = std::min<std::size_t>(static_cast<std::size_t>(k), sj.size());
    ASSERT_EQ(r.worst.size(), expect_n);
    std::vector<double> sorted = sj;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < r.worst.size(); ++i) {
      EXPECT_EQ(r.worst[i].scaled_jacobian, sorted[i]);
      EXPECT_EQ(r.worst[i].scaled_jacobian, sj[static_cast<std::size_t>(r.worst[i].id)]);
      EXPECT_EQ(r.worst[i].layer, m.layer[static_cast<std::size_t>(r.worst[i].id)]);
      if (i > 0) {
        EXPECT_LE(r.worst[i - 1].scaled_jacobian, r.worst[i].scaled_jacobian);
      }
    }
  }
}

TEST(HexReport, TiesInTheWorstListAreOrderedById) {
  const HexMesh m = test::hex_grid(4, 1, 1);  // all SJ = 1
  QualityOptions o;
  o.worst_count = 3;
  const QualityReport r = hex_quality_report(m, o);
  ASSERT_EQ(r.worst.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(r.worst[i].id, static_cast<Index>(i));
}

TEST(HexReport, ThresholdCountsAreStrictlyBelow) {
  const HexMesh m = mixed_quality_mesh();
  const auto sj = hex_scaled_jacobians(m);
  QualityOptions o;
  o.thresholds = {0.0, 0.2, 0.5, 0.8, 1.0};
  const QualityReport r = hex_quality_report(m, o);
  ASSERT_EQ(r.below.size(), o.thresholds.size());
  for (std::size_t i = 0; i < r.below.size(); ++i) {
    EXPECT_EQ(r.below[i].threshold, o.thresholds[i]);
    EXPECT_EQ(r.below[i].count, static_cast<std::size_t>(std::count_if(
                                    sj.begin(), sj.end(), [&](double v) { return v < o.thresholds[i]; })));
  }
  EXPECT_EQ(r.n_inverted,
            static_cast<std::size_t>(std::count_if(sj.begin(), sj.end(), [](double v) { return v <= 0; })));
}

TEST(HexReport, LayerSummariesMatchBruteForce) {
  HexMesh m = mixed_quality_mesh();
  const auto sj = hex_scaled_jacobians(m);
  const QualityReport r = hex_quality_report(m);
  ASSERT_EQ(r.layers.size(), 3u);
  for (const LayerSummary& l : r.layers) {
    double mn = 1e300, sum = 0;
    std::size_t n = 0, inv = 0;
    for (std::size_t h = 0; h < sj.size(); ++h) {
      if (m.layer[h] != l.layer) continue;
      mn = std::min(mn, sj[h]);
      sum += sj[h];
      ++n;
      inv += sj[h] <= 0;
    }
    EXPECT_EQ(l.n_elements, n);
    EXPECT_EQ(l.min_scaled_jacobian, mn);
    EXPECT_NEAR(l.mean_scaled_jacobian, sum / static_cast<double>(n), 1e-14);
    EXPECT_EQ(l.n_inverted, inv);
    EXPECT_EQ(sj[static_cast<std::size_t>(l.worst)], mn);
  }
  m.layer.clear();
  const QualityReport no_layers = hex_quality_report(m);
  EXPECT_TRUE(no_layers.layers.empty());
  for (const WorstElement& w : no_layers.worst) EXPECT_EQ(w.layer, -1);
}

TEST(HexReport, KeepElementsReturnsEveryElement) {
  const HexMesh m = mixed_quality_mesh();
  QualityOptions o;
  o.keep_elements = true;
  const QualityReport r = hex_quality_report(m, o);
  const auto all = hex_metrics(m);
  ASSERT_EQ(r.elements.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    for (Metric k : all_metrics) EXPECT_EQ(r.elements[i].get(k), all[i].get(k));
  EXPECT_TRUE(hex_quality_report(m).elements.empty());
}

TEST(HexReport, SweptFrustumHasMinimumTwoRootTwoThirds) {
  // A 10x10 grid on the unit square swept to the centred 0.5 square over height 1 in 4 linear
  // layers: the boundary hexes' side edges have the frustum's slope, so min SJ = 2*sqrt(2)/3.
  const int n = 10, layers = 4;
  HexMesh m;
  for (int k = 0; k <= layers; ++k) {
    const double t = static_cast<double>(k) / layers, s = 1.0 - 0.5 * t;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i)
        m.nodes.emplace_back((static_cast<double>(i) / n - 0.5) * s, (static_cast<double>(j) / n - 0.5) * s,
                             t);
  }
  auto id = [&](int i, int j, int k) { return static_cast<Index>(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k < layers; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                           id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
                           id(i, j + 1, k + 1)});
  const QualityReport r = hex_quality_report(m);
  EXPECT_NEAR(r.scaled_jacobian.min, 2.0 * std::sqrt(2.0) / 3.0, 1e-12);
  EXPECT_EQ(r.n_inverted, 0u);
  EXPECT_LE(r.scaled_jacobian.max, 1.0 + 1e-15);
}

TEST(HexReport, EmptyMesh) {
  const QualityReport r = hex_quality_report(HexMesh{});
  EXPECT_EQ(r.n_elements, 0u);
  EXPECT_EQ(r.scaled_jacobian.count, 0u);
  EXPECT_TRUE(std::isnan(r.scaled_jacobian.min));
  EXPECT_TRUE(r.worst.empty());
  EXPECT_EQ(std::accumulate(r.histogram.counts.begin(), r.histogram.counts.end(), std::size_t{0}), 0u);
}

TEST(HexReport, ErrorsNameTheElement) {
  HexMesh m = test::hex_grid(2, 2, 1);
  m.hexes[3][5] = 1000;
  try {
    hex_quality_report(m);
    FAIL() << "expected InvalidMeshError";
  } catch (const InvalidMeshError& e) {
    EXPECT_EQ(e.element(), 3);
    EXPECT_EQ(e.vertex(), 1000);
    EXPECT_NE(std::string(e.what()).find("Hex 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(hex_scaled_jacobians(m), InvalidMeshError);
  EXPECT_THROW(hex_corners(m, 3), InvalidMeshError);
  EXPECT_THROW(hex_corners(m, 4), InvalidMeshError);

  HexMesh nan_mesh = test::hex_grid(1, 1, 1);
  nan_mesh.nodes[6].y() = std::nan("");
  try {
    hex_quality_report(nan_mesh);
    FAIL() << "expected InvalidMeshError";
  } catch (const InvalidMeshError& e) {
    EXPECT_EQ(e.vertex(), 6);
  }

  HexMesh bad_layers = test::hex_grid(2, 1, 1);
  bad_layers.layer.pop_back();
  EXPECT_THROW(hex_quality_report(bad_layers), InvalidMeshError);
}

TEST(HexReport, BadOptionsAreRejected) {
  const HexMesh m = test::hex_grid(1, 1, 1);
  QualityOptions o;
  o.histogram_bins = 0;
  EXPECT_THROW(hex_quality_report(m, o), InvalidInputError);
  o = {};
  o.histogram_min = 1.0;
  EXPECT_THROW(hex_quality_report(m, o), InvalidInputError);
  o = {};
  o.worst_count = -1;
  EXPECT_THROW(hex_quality_report(m, o), InvalidInputError);
  o = {};
  o.thresholds = {std::nan("")};
  EXPECT_THROW(hex_quality_report(m, o), InvalidInputError);
}

}  // namespace
}  // namespace rigidsweep

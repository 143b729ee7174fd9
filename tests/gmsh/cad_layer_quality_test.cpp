// The CAD sweep's per-volume layer quality (issue 15, part 4): each volume's per-layer min and
// mean hex scaled Jacobian against the test's own Verdict scaled Jacobian of the written mesh, and
// the rule min SJ(interior layers) >= min(SJ(layer 0), SJ(last layer)) - 0.02 on CAD examples.
#include <gtest/gtest.h>

#ifdef RIGIDSWEEP_HAVE_GMSH
#include <algorithm>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <string>
#include <vector>

#include "sweep/sweep_test_util.hpp"
#include "util/index.hpp"
#endif

namespace rigidsweep {
namespace {

#ifndef RIGIDSWEEP_HAVE_GMSH

TEST(CadLayerQuality, NeedsTheGmshModule) {
  GTEST_SKIP() << "built without the Gmsh module (RIGIDSWEEP_WITH_GMSH)";
}

#else

using util::sz;

constexpr double tolerance = 0.02;

std::string cad_file(const std::string& stem) {
  return std::string(RIGIDSWEEP_SOURCE_DIR) + "/examples/cad/" + stem + ".step";
}

/// Per volume: the per-layer figures checked against an independent computation, the verdict on
/// the rule checked against them. \returns, per volume, whether the rule holds.
std::vector<bool> check_volumes(const CadSweepResult& r) {
  std::vector<bool> ok;
  const HexMesh& m = r.mesh;
  for (const CadVolumeReport& v : r.volumes) {
    Index b = 0;
    while (sz(b) + 1 < r.classification.volumes.size() &&
           r.classification.volumes[sz(b)].volume != v.classification.volume)
      ++b;
    std::vector<double> mn(sz(v.layers), 2.0), mean(sz(v.layers), 0.0);
    std::vector<Index> count(sz(v.layers), 0);
    for (std::size_t h = 0; h < m.hexes.size(); ++h) {
      if ((m.block.empty() ? 0 : m.block[h]) != b) continue;
      std::array<Vec3, 8> p;
      for (std::size_t k = 0; k < 8; ++k) p[k] = m.nodes[sz(m.hexes[h][k])];
      const double s = test::hex_sj(p);
      const Index k = m.layer[h];
      EXPECT_GE(k, 0);
      EXPECT_LT(k, v.layers);
      if (k < 0 || k >= v.layers) continue;
      mn[sz(k)] = std::min(mn[sz(k)], s);
      mean[sz(k)] += s;
      ++count[sz(k)];
    }
    EXPECT_EQ(v.per_layer_min_sj.size(), sz(v.layers)) << v.classification.name;
    EXPECT_EQ(v.per_layer_mean_sj.size(), sz(v.layers)) << v.classification.name;
    if (v.per_layer_min_sj.size() != sz(v.layers) || v.per_layer_mean_sj.size() != sz(v.layers)) {
      ok.push_back(false);
      continue;
    }
    for (std::size_t k = 0; k < sz(v.layers); ++k) {
      EXPECT_EQ(count[k], v.source_quads) << v.classification.name << " layer " << k;
      EXPECT_NEAR(v.per_layer_min_sj[k], mn[k], 1e-12) << v.classification.name << " layer " << k;
      EXPECT_NEAR(v.per_layer_mean_sj[k], mean[k] / static_cast<double>(count[k]), 1e-9)
          << v.classification.name << " layer " << k;
    }
    EXPECT_NEAR(v.min_scaled_jacobian, *std::min_element(mn.begin(), mn.end()), 1e-12);
    // The caps' planar quality: a hex's scaled Jacobian at a corner on a cap is at most the cap's
    // corner's planar one, so layer 0 cannot beat the source cap, nor the last layer the target.
    EXPECT_GT(v.source_face_min_planar_sj, 0.0);
    EXPECT_GT(v.end_face_min_planar_sj, 0.0);
    EXPECT_LE(mn.front(), v.source_face_min_planar_sj + 1e-6) << v.classification.name;
    EXPECT_LE(mn.back(), v.end_face_min_planar_sj + 1e-6) << v.classification.name;
    const double ends = std::min(mn.front(), mn.back());
    bool holds = true;
    for (std::size_t k = 1; k + 1 < mn.size(); ++k) holds = holds && mn[k] >= ends - tolerance;
    EXPECT_EQ(v.interior_layers_ok, holds) << v.classification.name;
    const bool noted = std::any_of(v.notes.begin(), v.notes.end(), [](const std::string& n) {
      return n.find("interior hex layer") != std::string::npos;
    });
    EXPECT_EQ(noted, !holds) << v.classification.name;
    ok.push_back(holds);
  }
  return ok;
}

class CadLayerQuality : public ::testing::TestWithParam<std::string> {};

TEST_P(CadLayerQuality, InteriorLayersKeepTheEndLayersQuality) {
  CadSweepSpec spec;
  spec.file = cad_file(GetParam());
  const CadSweepResult r = sweep_cad(spec);
  ASSERT_FALSE(r.volumes.empty());
  const std::vector<bool> ok = check_volumes(r);
  for (std::size_t i = 0; i < ok.size(); ++i)
    EXPECT_TRUE(ok[i]) << "volume " << r.volumes[i].classification.name << ": an interior layer is worse "
                       << "than the end layers by more than " << tolerance;
}

INSTANTIATE_TEST_SUITE_P(Examples, CadLayerQuality,
                         ::testing::Values("loft_circle_square", "twisted_loft", "bent_pipe", "stacked"));

// The rule can fail, and the report says so: with every interior layer projected from its ring
// (layers_method deform), the plate-with-a-hole loft's middle layers come out near 0.10 against
// 0.23 at the ends.
TEST(CadLayerQualityViolation, IsReportedPerVolume) {
  CadSweepSpec spec;
  spec.file = cad_file("plate_hole_loft");
  spec.layers_method = LayersMethod::deform;
  const CadSweepResult r = sweep_cad(spec);
  const std::vector<bool> ok = check_volumes(r);
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_FALSE(ok[0]) << "this case no longer violates the rule: the check of the note needs another case";
}

#endif

}  // namespace
}  // namespace rigidsweep

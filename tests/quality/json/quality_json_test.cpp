// The JSON form of a quality report: every figure present, non-finite numbers as null, atomic write.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <rigidsweep/config/quality_json.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/quality/face_quality.hpp>
#include <rigidsweep/quality/hex_quality.hpp>

namespace rigidsweep {
namespace {

HexMesh small_hex_mesh() {
  HexMesh m;
  for (int k = 0; k <= 2; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 2; ++i) m.nodes.emplace_back(i, j, k);
  auto id = [](int i, int j, int k) { return static_cast<Index>(i + 3 * (j + 2 * k)); };
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 2; ++i) {
      m.hexes.push_back({id(i, 0, k), id(i + 1, 0, k), id(i + 1, 1, k), id(i, 1, k), id(i, 0, k + 1),
                         id(i + 1, 0, k + 1), id(i + 1, 1, k + 1), id(i, 1, k + 1)});
      m.layer.push_back(k);
    }
  m.nodes[static_cast<std::size_t>(id(1, 1, 1))] += Vec3(0.3, -0.2, 0.1);
  Hex& h = m.hexes[3];
  h = Hex{h[4], h[5], h[6], h[7], h[0], h[1], h[2], h[3]};  // inverted
  return m;
}

TEST(QualityJson, HexReportRoundTripsItsFigures) {
  const HexMesh m = small_hex_mesh();
  QualityOptions o;
  o.keep_elements = true;
  o.worst_count = 2;
  const QualityReport r = hex_quality_report(m, o);
  QualityReportContext c;
  c.version = "9.9";
  c.mesh_file = "mesh.msh";
  c.mesh_kind = "hex";
  c.total_seconds = 0.5;
  const nlohmann::json j = nlohmann::json::parse(quality_report_json(r, c));
  EXPECT_EQ(j["program"], "rigidsweep 9.9");
  EXPECT_EQ(j["mesh"]["file"], "mesh.msh");
  EXPECT_EQ(j["mesh"]["kind"], "hex");
  EXPECT_EQ(j["elements"]["total"], 4);
  EXPECT_EQ(j["elements"]["hexes"], 4);
  EXPECT_EQ(j["inverted_count"], r.n_inverted);
  EXPECT_EQ(r.n_inverted, 1u);
  for (Metric k : all_metrics) {
    const auto& s = j["metrics"][std::string(metric_name(k))];
    EXPECT_EQ(s["count"], r.stats(k).count);
    EXPECT_DOUBLE_EQ(s["min"].get<double>(), r.stats(k).min) << metric_name(k);
    EXPECT_DOUBLE_EQ(s["mean"].get<double>(), r.stats(k).mean) << metric_name(k);
    EXPECT_DOUBLE_EQ(s["max"].get<double>(), r.stats(k).max) << metric_name(k);
    EXPECT_EQ(j["element_metrics"][std::string(metric_name(k))].size(), 4u);
  }
  EXPECT_EQ(j["metrics"]["scaled_jacobian"]["acceptable"][0], 0.5);
  EXPECT_TRUE(j["metrics"]["edge_ratio"]["acceptable"][1].is_null());  // Verdict gives no bound
  const auto counts = j["histogram"]["counts"].get<std::vector<std::size_t>>();
  EXPECT_EQ(counts, r.histogram.counts);
  EXPECT_EQ(j["histogram"]["edges"].size(), counts.size() + 1);
  ASSERT_EQ(j["worst"].size(), 2u);
  EXPECT_EQ(j["worst"][0]["id"], 3);
  EXPECT_EQ(j["worst"][0]["layer"], 1);
  EXPECT_EQ(j["worst"][0]["centroid"].size(), 3u);
  EXPECT_DOUBLE_EQ(j["worst"][0]["scaled_jacobian"].get<double>(), r.worst[0].scaled_jacobian);
  ASSERT_EQ(j["layers"].size(), 2u);
  EXPECT_EQ(j["layers"][1]["inverted_count"], 1);
  ASSERT_EQ(j["below"].size(), 2u);
  EXPECT_EQ(j["below"][1]["threshold"], 0.5);
  EXPECT_EQ(j["times"]["total_seconds"], 0.5);
  EXPECT_FALSE(j["times"].contains("read_seconds"));
}

TEST(QualityJson, NonFiniteNumbersAreNull) {
  // Triangles have no skew: the statistics are empty and their min/mean/max null.
  PolyMesh2 m;
  m.points = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  m.faces = {Face::tri(0, 1, 2)};
  const nlohmann::json j = nlohmann::json::parse(quality_report_json(planar_quality_report(m)));
  EXPECT_EQ(j["metrics"]["skew"]["count"], 0);
  EXPECT_TRUE(j["metrics"]["skew"]["min"].is_null());
  EXPECT_TRUE(j["metrics"]["skew"]["argmin"].is_null());
  EXPECT_EQ(j["elements"]["dominant_type"], "triangle");
  EXPECT_TRUE(j["worst"][0]["layer"].is_null());
  EXPECT_FALSE(j.contains("element_metrics"));
  EXPECT_FALSE(j.contains("mesh"));
}

TEST(QualityJson, WriteIsAtomicAndReadable) {
  const auto dir = std::filesystem::temp_directory_path() / "rigidsweep_quality_json_test";
  std::filesystem::create_directories(dir);
  const auto path = dir / "report.json";
  const QualityReport r = planar_quality_report(make_grid(3, 2));
  write_quality_report(path, r);
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["elements"]["quads"], 6);
  EXPECT_DOUBLE_EQ(j["metrics"]["scaled_jacobian"]["min"].get<double>(), 1.0);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u);  // no temporary left behind
  EXPECT_THROW(write_quality_report(dir / "missing" / "r.json", r), IoError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rigidsweep

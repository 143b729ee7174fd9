// The CAD import's fragment per cluster of touching bounding boxes (docs/CAD_SWEEP.md, "Reading the
// geometry"): the clusters join boxes in contact at a face, an edge or a corner, and fragmenting
// each cluster alone gives the model one fragment of everything gives.
#include <gtest/gtest.h>

#ifdef RIGIDSWEEP_HAVE_GMSH
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
#include <rigidsweep/sweep/cad_groups.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "gmsh/cad_model.hpp"
#ifdef RIGIDSWEEP_TEST_GMSH_API
#include <gmsh.h>
#endif
#endif

namespace rigidsweep {
namespace {

#ifndef RIGIDSWEEP_HAVE_GMSH
TEST(CadImport, NeedsTheGmshModule) {
  GTEST_SKIP() << "built without the Gmsh module";
}
#else

using gmsh_detail::Box3;
using gmsh_detail::touching_clusters;

Box3 box(double x, double y, double z, double dx, double dy, double dz) {
  Box3 b;
  b.lo[0] = x, b.lo[1] = y, b.lo[2] = z;
  b.hi[0] = x + dx, b.hi[1] = y + dy, b.hi[2] = z + dz;
  return b;
}

TEST(CadImportClusters, FaceEdgeAndCornerContactJoinAGapDoesNot) {
  const std::vector<Box3> boxes{
      box(0, 0, 0, 1, 1, 1),          // 0
      box(1, 0, 0, 1, 1, 1),          // 1: face contact with 0
      box(3, 3, 0, 1, 1, 1),          // 2
      box(4, 4, 0, 1, 1, 1),          // 3: edge contact with 2
      box(6, 6, 6, 1, 1, 1),          // 4
      box(7, 7, 7, 1, 1, 1),          // 5: corner contact with 4
      box(10, 0, 0, 1, 1, 1),         // 6: alone, 1e-3 from 7
      box(11.001, 0, 0, 1, 1, 1),     // 7
      box(-5, -5, -5, 20, 0.5, 0.5),  // 8: long in x, overlaps nothing (y, z below everything)
  };
  const auto c = touching_clusters(boxes, 1e-6);
  const std::vector<std::vector<std::size_t> > want{{0, 1}, {2, 3}, {4, 5}, {6}, {7}, {8}};
  EXPECT_EQ(c, want);
  // A tolerance wider than the gap joins it; nothing else changes.
  const std::vector<std::vector<std::size_t> > wider{{0, 1}, {2, 3}, {4, 5}, {6, 7}, {8}};
  EXPECT_EQ(touching_clusters(boxes, 2e-3), wider);
}

TEST(CadImportClusters, ChainsJoinTransitivelyWhateverTheOrder) {
  // A staircase of boxes each touching the next at a corner, given out of order: one cluster.
  std::vector<Box3> boxes;
  for (int k : {5, 2, 7, 0, 3, 6, 1, 4}) boxes.push_back(box(k, k, k, 1, 1, 1));
  boxes.push_back(box(100, 0, 0, 1, 1, 1));
  const auto c = touching_clusters(boxes, 1e-9);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0], (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(c[1], (std::vector<std::size_t>{8}));
  EXPECT_TRUE(touching_clusters({}, 1.0).empty());
}

#ifdef RIGIDSWEEP_TEST_GMSH_API
/// What the classification says about one volume, by geometry (tags may differ between files).
using VolumeKey = std::tuple<std::vector<long>, bool, long, long, Index, std::size_t>;

long rounded(double area) {
  return std::lround(area * 1e6);
}

struct Summary {
  std::size_t faces = 0, curves = 0, vertices = 0;
  std::multiset<VolumeKey> volumes;
  std::multiset<std::multiset<VolumeKey> > groups;
};

Summary summarize(const CadClassification& cls) {
  const CadTopology& t = cls.topology;
  Summary s;
  s.faces = t.faces.size();
  s.curves = t.curves.size();
  std::set<int> vertices;
  for (const auto& [tag, c] : t.curves) vertices.insert({c.start_vertex, c.end_vertex});
  vertices.erase(0);
  s.vertices = vertices.size();
  auto area = [&](int f) { return f == 0 ? -1L : rounded(t.faces.at(f).area); };
  std::vector<VolumeKey> keys;
  for (std::size_t i = 0; i < cls.volumes.size(); ++i) {
    std::vector<long> faces;
    for (int f : t.volumes[i].faces) faces.push_back(area(f));
    std::sort(faces.begin(), faces.end());
    const CadVolumeClass& v = cls.volumes[i];
    keys.emplace_back(faces, v.sweepable, area(v.source), area(v.target), cls.layers[i], v.linking.size());
    s.volumes.insert(keys.back());
  }
  for (const CadSweepGroup& g : cad_sweep_groups(cls)) {
    std::multiset<VolumeKey> members;
    for (std::size_t i : g.volumes) members.insert(keys[i]);
    s.groups.insert(members);
  }
  return s;
}

/// Two separate stacks, a rod in its tube, two boxes meeting at an edge, two at a corner and a lone
/// box, as separate solids; written unfragmented (STEP) and fragmented all at once (BREP).
void write_models(const std::string& parts, const std::string& whole) {
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::model::add("clusters");
  namespace occ = gmsh::model::occ;
  occ::addBox(0, 0, 0, 1, 1, 1);
  occ::addBox(0, 0, 1, 1, 1, 0.5);
  occ::addCylinder(3.5, 0.5, 0, 0, 0, 1, 0.4);
  occ::addCylinder(3.5, 0.5, 1, 0, 0, 0.7, 0.4);
  occ::addCylinder(6.5, 0.5, 0, 0, 0, 1, 0.3);
  const int outer = occ::addCylinder(6.5, 0.5, 0, 0, 0, 1, 0.6);
  const int inner = occ::addCylinder(6.5, 0.5, 0, 0, 0, 1, 0.3);
  gmsh::vectorpair out;
  std::vector<gmsh::vectorpair> map;
  occ::cut({{3, outer}}, {{3, inner}}, out, map);
  occ::addBox(0, 3, 0, 1, 1, 1);
  occ::addBox(1, 4, 0, 1.2, 1, 1);  // meets the last one along the edge x = 1, y = 4
  occ::addBox(0, 6, 0, 1, 1, 1);
  occ::addBox(1, 7, 1, 1, 0.8, 1);  // meets the last one at the corner (1, 7, 1)
  occ::addBox(4, 4, 0, 1, 1.5, 1);
  occ::synchronize();
  gmsh::write(parts);
  gmsh::vectorpair vols;
  gmsh::model::getEntities(vols, 3);
  occ::fragment({vols.front()}, gmsh::vectorpair(vols.begin() + 1, vols.end()), out, map);
  occ::synchronize();
  gmsh::write(whole);
  gmsh::finalize();
}

TEST(CadImport, FragmentPerClusterClassifiesAsOneFragmentOfEverything) {
  const auto dir = std::filesystem::temp_directory_path() / "rigidsweep_cad_import_test";
  std::filesystem::create_directories(dir);
  const std::string parts = (dir / "parts.step").string(), whole = (dir / "whole.brep").string();
  try {
    write_models(parts, whole);
  } catch (const std::string& e) {
    FAIL() << "Gmsh: " << e;
  }
  CadSweepSpec spec;
  spec.file = parts;
  const CadClassification clustered = classify_cad(spec);
  spec.file = whole;
  const CadClassification reference = classify_cad(spec);
  std::filesystem::remove_all(dir);

  ASSERT_EQ(clustered.volumes.size(), 11u);
  const Summary a = summarize(clustered), b = summarize(reference);
  // Shared faces, curves and vertices appear once: an edge or a corner not fragmented together
  // would be there twice.
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.curves, b.curves);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.volumes, b.volumes);
  EXPECT_EQ(a.groups, b.groups);
  // Two stacks, the rod and its tube, the edge pair, the corner pair: 5 groups of 2; the lone box.
  std::multiset<std::size_t> sizes;
  for (const auto& g : a.groups) sizes.insert(g.size());
  EXPECT_EQ(sizes, (std::multiset<std::size_t>{1, 2, 2, 2, 2, 2}));
  // Volumes in ascending tag order, the order the classification always has.
  for (std::size_t i = 1; i < clustered.topology.volumes.size(); ++i)
    EXPECT_LT(clustered.topology.volumes[i - 1].tag, clustered.topology.volumes[i].tag);
}
#endif

#endif

}  // namespace
}  // namespace rigidsweep

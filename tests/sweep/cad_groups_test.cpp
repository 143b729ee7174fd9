// Groups of touching CAD volumes and their assignment to ranks (docs/MPI.md): pure topology, from
// hand-made topologies (volumes that share a face, only a curve, only a vertex, or nothing).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad_groups.hpp>
#include <set>

namespace rigidsweep {
namespace {

/// A face with one loop of the given curves; curves are made with the given end vertices.
struct Topo {
  CadClassification cls;
  void curve(int tag, int a, int b) { cls.topology.curves[tag] = CadCurve{tag, a, b, 1.0, "Line"}; }
  void face(int tag, std::vector<int> curves, double area = 1.0) {
    CadFace f;
    f.tag = tag;
    f.area = area;
    CadLoop loop;
    for (int c : curves) loop.push_back({c, false});
    f.loops.push_back(loop);
    cls.topology.faces[tag] = f;
  }
  void volume(int tag, std::vector<int> faces) {
    cls.topology.volumes.push_back(CadVolume{tag, "v" + std::to_string(tag), faces});
    CadVolumeClass c;
    c.volume = tag;
    c.name = "v" + std::to_string(tag);
    c.sweepable = true;
    c.source = faces.front();
    cls.volumes.push_back(c);
    cls.layers.push_back(2);
  }
};

Topo six_volumes() {
  Topo t;
  for (int c = 100; c < 110; ++c) t.curve(c, 2 * c, 2 * c + 1);
  t.curve(200, 1000, 1001);  // shares vertex 1000 with curve 201 only
  t.curve(201, 1000, 1002);
  t.face(10, {100, 101});
  t.face(11, {100, 102});  // curve 100 shared with face 10
  t.face(12, {103});
  t.face(13, {104, 201});  // shared by two volumes
  t.face(14, {200});
  t.face(15, {105});
  t.volume(5, {10});
  t.volume(1, {11});
  t.volume(3, {12, 13});
  t.volume(7, {13});
  t.volume(9, {14});
  t.volume(2, {15});
  return t;
}

TEST(CadSweepGroups, FacesCurvesAndVerticesJoinVolumesAndGroupsGoBySmallestTag) {
  const Topo t = six_volumes();
  const std::vector<CadSweepGroup> g = cad_sweep_groups(t.cls, 1.0);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].volumes, (std::vector<std::size_t>{0, 1}));     // tags 5 and 1: a shared curve
  EXPECT_EQ(g[1].volumes, (std::vector<std::size_t>{5}));        // tag 2, alone
  EXPECT_EQ(g[2].volumes, (std::vector<std::size_t>{2, 3, 4}));  // a shared face, then a shared vertex
  // Every volume in exactly one group.
  std::multiset<std::size_t> all;
  for (const CadSweepGroup& x : g) all.insert(x.volumes.begin(), x.volumes.end());
  EXPECT_EQ(all, (std::multiset<std::size_t>{0, 1, 2, 3, 4, 5}));
}

TEST(CadSweepGroups, CostIsSourceQuadsTimesLayers) {
  Topo t = six_volumes();
  t.cls.topology.faces[15].area = 4.0;
  t.cls.layers[5] = 3;
  const std::vector<CadSweepGroup> coarse = cad_sweep_groups(t.cls, 0.5),
                                   fine = cad_sweep_groups(t.cls, 0.25);
  EXPECT_DOUBLE_EQ(coarse[1].cost, 4.0 / 0.25 * 3);
  for (std::size_t k = 0; k < coarse.size(); ++k) EXPECT_NEAR(fine[k].cost, 4.0 * coarse[k].cost, 1e-9);
  // A volume that cannot be swept still counts (by its largest face).
  t.cls.volumes[5].sweepable = false;
  EXPECT_GT(cad_sweep_groups(t.cls, 0.5)[1].cost, 0.0);
}

TEST(CadSweepGroups, SizeZeroUsesTheClassificationsSize) {
  Topo t = six_volumes();
  t.cls.size = 0.5;
  const auto a = cad_sweep_groups(t.cls), b = cad_sweep_groups(t.cls, 0.5);
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].cost, b[k].cost);
}

TEST(AssignGroupsToRanks, GreedyLongestFirstIsBalancedAndDeterministic) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> cost(1.0, 100.0);
  std::vector<CadSweepGroup> g(200);
  for (CadSweepGroup& x : g) x.cost = cost(rng);
  const double biggest =
      std::max_element(g.begin(), g.end(), [](auto& a, auto& b) { return a.cost < b.cost; })->cost;
  for (int n : {1, 2, 3, 7, 64}) {
    const std::vector<int> r = assign_groups_to_ranks(g, n);
    ASSERT_EQ(r.size(), g.size());
    std::vector<double> load(static_cast<std::size_t>(n), 0.0);
    for (std::size_t k = 0; k < g.size(); ++k) {
      ASSERT_GE(r[k], 0);
      ASSERT_LT(r[k], n);
      load[static_cast<std::size_t>(r[k])] += g[k].cost;
    }
    const auto [lo, hi] = std::minmax_element(load.begin(), load.end());
    EXPECT_LE(*hi - *lo, biggest) << n << " ranks";  // greedy: never more than one group apart
    EXPECT_EQ(r, assign_groups_to_ranks(g, n));
  }
}

TEST(AssignGroupsToRanks, MoreRanksThanGroupsGivesOneGroupEachAndNoRanksIsRefused) {
  std::vector<CadSweepGroup> g(3);
  g[0].cost = 1.0;
  g[1].cost = 5.0;
  g[2].cost = 3.0;
  const std::vector<int> r = assign_groups_to_ranks(g, 4);
  EXPECT_EQ(std::set<int>(r.begin(), r.end()).size(), 3u);
  EXPECT_EQ(r[1], 0) << "the costliest group goes first, to rank 0";
  EXPECT_THROW(assign_groups_to_ranks(g, 0), InvalidInputError);
}

}  // namespace
}  // namespace rigidsweep

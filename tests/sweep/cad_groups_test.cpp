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

TEST(CadSweepGroups, VolumeCostsAddUpToTheGroupsCost) {
  Topo t = six_volumes();
  for (const CadSweepGroup& g : cad_sweep_groups(t.cls, 0.5)) {
    ASSERT_EQ(g.volume_costs.size(), g.volumes.size());
    EXPECT_NEAR(std::accumulate(g.volume_costs.begin(), g.volume_costs.end(), 0.0), g.cost, 1e-12);
  }
}

/// One big group of many volumes and small ones beside it.
std::vector<CadSweepGroup> big_and_small(std::size_t n_big, std::size_t n_small) {
  std::vector<CadSweepGroup> g;
  std::size_t v = 0;
  CadSweepGroup big;
  for (std::size_t k = 0; k < n_big; ++k) {
    big.volumes.push_back(v++);
    big.volume_costs.push_back(1.0 + static_cast<double>(k % 3));
    big.cost += big.volume_costs.back();
  }
  g.push_back(big);
  for (std::size_t k = 0; k < n_small; ++k) {
    CadSweepGroup s;
    s.volumes = {v++, v++};
    s.volume_costs = {1.0, 2.0};
    s.cost = 3.0;
    g.push_back(s);
  }
  return g;
}

TEST(PlanCadRanks, OnlyAGroupAboveARanksShareIsSplitAndItsPartsAreBalanced) {
  const std::vector<CadSweepGroup> g = big_and_small(60, 10);  // big: 119, small: 3 each, total 149
  const std::size_t nv = 60 + 20;
  CadSplitOptions o;
  o.surface_share = 0.25;
  for (int n : {2, 3, 4}) {
    const CadRankPlan p = plan_cad_ranks(g, nv, n, o);
    ASSERT_EQ(p.split.size(), g.size());
    EXPECT_EQ(p.split[0], 1) << n << " ranks: 119 > 149 / n";
    for (std::size_t k = 1; k < g.size(); ++k) EXPECT_EQ(p.split[k], 0) << "a small group stays whole";
    std::vector<double> load(static_cast<std::size_t>(n), 0.0);
    load[static_cast<std::size_t>(p.group_rank[0])] += o.surface_share * g[0].cost;
    for (std::size_t k = 0; k < g[0].volumes.size(); ++k)
      load[static_cast<std::size_t>(p.volume_rank[g[0].volumes[k]])] +=
          (1 - o.surface_share) * g[0].volume_costs[k];
    for (std::size_t k = 1; k < g.size(); ++k) {
      load[static_cast<std::size_t>(p.group_rank[k])] += g[k].cost;
      for (std::size_t v : g[k].volumes) EXPECT_EQ(p.volume_rank[v], p.group_rank[k]) << "whole: one rank";
    }
    const auto [lo, hi] = std::minmax_element(load.begin(), load.end());
    EXPECT_LE(*hi - *lo, o.surface_share * g[0].cost) << n << " ranks: apart by at most the largest item";
    EXPECT_GT(*lo, 0.0) << n << " ranks: every rank has work";
    const CadRankPlan again = plan_cad_ranks(g, nv, n, o);
    EXPECT_EQ(again.group_rank, p.group_rank);
    EXPECT_EQ(again.volume_rank, p.volume_rank);
  }
}

TEST(PlanCadRanks, NoSplitOnOneRankOrWhenDisabledIsTheGroupAssignment) {
  const std::vector<CadSweepGroup> g = big_and_small(8, 5);
  for (int n : {1, 2, 3}) {
    CadSplitOptions o;
    o.enabled = n == 1;  // one rank: nothing to split over
    const CadRankPlan p = plan_cad_ranks(g, 18, n, o);
    EXPECT_EQ(p.group_rank, assign_groups_to_ranks(g, n));
    for (char s : p.split) EXPECT_EQ(s, 0);
  }
  CadSplitOptions high;
  high.above_share = 100.0;
  for (char s : plan_cad_ranks(g, 18, 2, high).split) EXPECT_EQ(s, 0);
  EXPECT_THROW(plan_cad_ranks(g, 18, 0), InvalidInputError);
}

}  // namespace
}  // namespace rigidsweep

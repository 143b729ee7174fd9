// Groups of touching volumes (union-find over shared faces, curves and vertices) and their
// assignment to ranks (docs/MPI.md).
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad_groups.hpp>

#include "util/disjoint_sets.hpp"
#include "util/index.hpp"

namespace rigidsweep {

std::vector<CadSweepGroup> cad_sweep_groups(const CadClassification& cls, double size) {
  const CadTopology& topo = cls.topology;
  const std::size_t nv = topo.volumes.size();
  util::DisjointSets sets(nv);
  // Owner of each entity: the first volume seen with it; later volumes join its group.
  std::map<int, std::size_t> face_owner, curve_owner, vertex_owner;
  const auto join = [&](std::map<int, std::size_t>& owner, int tag, std::size_t v) {
    if (tag == 0) return;
    auto [it, fresh] = owner.try_emplace(tag, v);
    if (!fresh) sets.unite(it->second, v);
  };
  for (std::size_t v = 0; v < nv; ++v)
    for (int f : topo.volumes[v].faces) {
      join(face_owner, f, v);
      const auto face = topo.faces.find(f);
      if (face == topo.faces.end()) continue;
      for (const CadLoop& loop : face->second.loops)
        for (const CadLoopCurve& k : loop) {
          join(curve_owner, k.curve, v);
          const auto c = topo.curves.find(k.curve);
          if (c == topo.curves.end()) continue;
          join(vertex_owner, c->second.start_vertex, v);
          join(vertex_owner, c->second.end_vertex, v);
        }
    }
  if (!(size > 0.0)) size = cls.size;
  if (!(size > 0.0)) size = topo.model_size > 0.0 ? topo.model_size / 30.0 : 1.0;
  const auto cost_of = [&](std::size_t v) {
    const Index layers = v < cls.layers.size() ? std::max<Index>(1, cls.layers[v]) : 1;
    double area = 0.0;
    if (v < cls.volumes.size() && cls.volumes[v].sweepable && topo.faces.count(cls.volumes[v].source))
      area = topo.faces.at(cls.volumes[v].source).area;
    else  // not sweepable: it fails early, but count it as a box of its faces
      for (int f : topo.volumes[v].faces)
        if (topo.faces.count(f)) area = std::max(area, topo.faces.at(f).area);
    return std::max(1.0, area / (size * size)) * static_cast<double>(layers);
  };
  // Groups in order of their smallest volume tag.
  std::map<std::size_t, std::size_t> group_of_root;
  std::vector<std::size_t> by_tag(nv);
  std::iota(by_tag.begin(), by_tag.end(), std::size_t{0});
  std::sort(by_tag.begin(), by_tag.end(),
            [&](std::size_t a, std::size_t b) { return topo.volumes[a].tag < topo.volumes[b].tag; });
  std::vector<CadSweepGroup> groups;
  for (std::size_t v : by_tag) {
    auto [it, fresh] = group_of_root.try_emplace(sets.find(v), groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].volumes.push_back(v);
  }
  for (CadSweepGroup& g : groups) {
    std::sort(g.volumes.begin(), g.volumes.end());
    for (std::size_t v : g.volumes) {
      g.volume_costs.push_back(cost_of(v));
      g.cost += g.volume_costs.back();
    }
  }
  return groups;
}

std::vector<int> assign_groups_to_ranks(std::span<const CadSweepGroup> groups, int n_ranks) {
  if (n_ranks < 1) throw InvalidInputError(fmt::format("cannot share groups over {} ranks", n_ranks));
  std::vector<std::size_t> order(groups.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return groups[a].cost > groups[b].cost; });
  std::vector<double> load(util::sz(n_ranks), 0.0);
  std::vector<int> rank(groups.size(), 0);
  for (std::size_t g : order) {
    const auto least = std::min_element(load.begin(), load.end());
    rank[g] = static_cast<int>(least - load.begin());
    *least += groups[g].cost;
  }
  return rank;
}

CadRankPlan plan_cad_ranks(std::span<const CadSweepGroup> groups, std::size_t n_volumes, int n_ranks,
                           const CadSplitOptions& options) {
  if (n_ranks < 1) throw InvalidInputError(fmt::format("cannot share groups over {} ranks", n_ranks));
  CadRankPlan plan;
  plan.group_rank.assign(groups.size(), 0);
  plan.split.assign(groups.size(), 0);
  plan.volume_rank.assign(n_volumes, 0);
  double total = 0.0;
  for (const CadSweepGroup& g : groups) total += g.cost;
  const double fair = total / n_ranks;
  struct Item {
    double cost;
    std::size_t group;
    std::ptrdiff_t volume;  // -1: the whole group, or a split group's surface stage
  };
  std::vector<Item> items;
  const double share = std::clamp(options.surface_share, 0.0, 1.0);
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const CadSweepGroup& grp = groups[g];
    const bool split = options.enabled && n_ranks > 1 && grp.volumes.size() > 1 &&
                       grp.volume_costs.size() == grp.volumes.size() && grp.cost > options.above_share * fair;
    plan.split[g] = split ? 1 : 0;
    items.push_back({split ? share * grp.cost : grp.cost, g, -1});
    if (split)
      for (std::size_t k = 0; k < grp.volumes.size(); ++k)
        items.push_back({(1.0 - share) * grp.volume_costs[k], g, static_cast<std::ptrdiff_t>(k)});
  }
  // Stable: equal costs keep the order above (group, surface first, volume order).
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.cost > b.cost; });
  std::vector<double> load(util::sz(n_ranks), 0.0);
  for (const Item& it : items) {
    const auto least = std::min_element(load.begin(), load.end());
    const int r = static_cast<int>(least - load.begin());
    *least += it.cost;
    if (it.volume < 0)
      plan.group_rank[it.group] = r;
    else if (const std::size_t v = groups[it.group].volumes[static_cast<std::size_t>(it.volume)];
             v < n_volumes)
      plan.volume_rank[v] = r;
  }
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (!plan.split[g])
      for (std::size_t v : groups[g].volumes)
        if (v < n_volumes) plan.volume_rank[v] = plan.group_rank[g];
  return plan;
}

}  // namespace rigidsweep

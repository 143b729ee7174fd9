// The CAD sweep group by group (docs/MPI.md): a group swept alone, in any order, in a session of
// its own, gives exactly the part of the whole sweep that is its (nodes bit for bit, hexes, layers,
// blocks, face groups), which is what makes rigidsweep-mpi's files the same for any number of ranks.
#include <gtest/gtest.h>

#ifdef RIGIDSWEEP_HAVE_GMSH
#include <algorithm>
#include <filesystem>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad_session.hpp>
#include <string>
#include <vector>
#endif

namespace rigidsweep {
namespace {

#ifndef RIGIDSWEEP_HAVE_GMSH
TEST(CadSession, NeedsTheGmshModule) {
  GTEST_SKIP() << "built without the Gmsh module";
}
#else

std::string example(const std::string& stem) {
  return (std::filesystem::path(RIGIDSWEEP_SOURCE_DIR) / "examples" / "cad" / (stem + ".step")).string();
}

TEST(CadSession, EachGroupAloneIsItsSliceOfTheWholeSweep) {
  CadSweepSpec spec;
  spec.file = example("pin_array");
  const CadSweepResult whole = sweep_cad(spec);
  std::vector<CadSweepResult> alone;
  std::vector<CadSweepGroup> groups;
  {
    CadSweepSession session(spec);
    groups = session.groups();
    ASSERT_EQ(groups.size(), 6u) << "four rod-in-tube pairs and two columns";
    alone.resize(groups.size());
    // Backwards, and the last group twice: nothing carries over from one pass to the next.
    for (std::size_t g = groups.size(); g-- > 0;) alone[g] = session.sweep_group(g);
    const CadSweepResult again = session.sweep_group(groups.size() - 1);
    EXPECT_EQ(again.mesh.nodes, alone.back().mesh.nodes);
  }
  Index node_at = 0, hex_at = 0;
  std::size_t surface_at = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const HexMesh& m = alone[g].mesh;
    ASSERT_GT(m.n_hexes(), 0);
    for (Index v = 0; v < m.n_nodes(); ++v)
      ASSERT_EQ(m.nodes[static_cast<std::size_t>(v)], whole.mesh.nodes[static_cast<std::size_t>(node_at + v)])
          << "group " << g << " node " << v;
    for (Index h = 0; h < m.n_hexes(); ++h) {
      const std::size_t w = static_cast<std::size_t>(hex_at + h), k = static_cast<std::size_t>(h);
      for (std::size_t c = 0; c < 8; ++c) ASSERT_EQ(m.hexes[k][c] + node_at, whole.mesh.hexes[w][c]);
      ASSERT_EQ(m.layer[k], whole.mesh.layer[w]);
      ASSERT_EQ(m.block[k], whole.mesh.block[w]);
      // The block is a volume of this group.
      ASSERT_TRUE(std::count(groups[g].volumes.begin(), groups[g].volumes.end(),
                             static_cast<std::size_t>(m.block[k])) == 1);
    }
    for (const FaceGroup& s : m.surfaces) {
      const FaceGroup& ws = whole.mesh.surfaces[surface_at++];
      EXPECT_EQ(s.name, ws.name);
      EXPECT_EQ(s.quads.size(), ws.quads.size());
    }
    node_at += m.n_nodes();
    hex_at += m.n_hexes();
  }
  EXPECT_EQ(node_at, whole.mesh.n_nodes());
  EXPECT_EQ(hex_at, whole.mesh.n_hexes());
  EXPECT_EQ(surface_at, whole.mesh.surfaces.size());
  // Joined in group order, the parts are the whole sweep.
  const CadSweepResult joined = concatenate_cad_results(std::move(alone), whole.classification);
  EXPECT_EQ(joined.mesh.nodes, whole.mesh.nodes);
  EXPECT_EQ(joined.mesh.hexes, whole.mesh.hexes);
  EXPECT_EQ(joined.mesh.block_names, whole.mesh.block_names);
  EXPECT_EQ(joined.surface_face, whole.surface_face);
  ASSERT_EQ(joined.volumes.size(), whole.volumes.size());
  for (std::size_t v = 0; v < joined.volumes.size(); ++v)
    EXPECT_EQ(joined.volumes[v].worst_hex, whole.volumes[v].worst_hex) << v;
}

TEST(CadSession, SecondOrderPartsKeepEveryCornerNodeBeforeTheMidNodes) {
  CadSweepSpec spec;
  spec.file = example("rod_in_tube");
  spec.element = HexElement::hex20;
  const CadSweepResult r = sweep_cad(spec);
  ASSERT_EQ(r.mesh.nodes_per_hex, 20);
  Index corners = 0;
  for (const Hex& h : r.mesh.hexes)
    for (Index v : h) corners = std::max(corners, v + 1);
  for (const Hex27& h : r.mesh.hexes2)
    for (std::size_t k = 8; k < 20; ++k) EXPECT_GE(h[k], corners);
  // Two parts of the same mesh joined: the corners of both first.
  std::vector<CadSweepResult> two{r, r};
  const CadSweepResult j = concatenate_cad_results(std::move(two), r.classification);
  ASSERT_EQ(j.mesh.n_nodes(), 2 * r.mesh.n_nodes());
  for (const Hex27& h : j.mesh.hexes2) {
    for (std::size_t k = 0; k < 8; ++k) EXPECT_LT(h[k], 2 * corners);
    for (std::size_t k = 8; k < 20; ++k) EXPECT_GE(h[k], 2 * corners);
  }
  for (std::size_t k = 0; k < 20; ++k)
    EXPECT_EQ(j.mesh.nodes[static_cast<std::size_t>(j.mesh.hexes2.back()[k])],
              r.mesh.nodes[static_cast<std::size_t>(r.mesh.hexes2.back()[k])]);
}

TEST(CadSession, AGroupsSurfaceStageThenItsVolumesInAnyOrderIsTheGroupsSweep) {
  // stacked: three volumes in one group, each one's target the next one's source.
  CadSweepSpec spec;
  spec.file = example("stacked");
  CadSweepSession session(spec);
  ASSERT_EQ(session.groups().size(), 1u);
  // A group the model does not have is refused by both, before any work.
  EXPECT_THROW(session.sweep_group(1), InvalidInputError);
  EXPECT_THROW(session.sweep_group_surfaces(1), InvalidInputError);
  const CadSweepResult whole = session.sweep_group(0);
  CadGroupSurface surface = session.sweep_group_surfaces(0);
  ASSERT_EQ(surface.volumes.size(), 3u);
  EXPECT_EQ(surface.n_nodes, whole.mesh.n_nodes());
  EXPECT_EQ(surface.n_hexes, whole.mesh.n_hexes());
  // A volume's surface data stand alone: its nodes are the whole mesh's at their ids.
  for (const CadVolumeSurface& v : surface.volumes) {
    ASSERT_EQ(v.x.size(), v.id.size());
    for (std::size_t k = 0; k < v.x.size(); ++k)
      ASSERT_EQ(v.x[k], whole.mesh.nodes[static_cast<std::size_t>(v.id[k])]) << "volume " << v.volume;
    EXPECT_EQ(v.rings.size(), v.boundary.size() * static_cast<std::size_t>(v.layers + 1));
  }
  const CadSweepSpec& s = session.spec();
  const CadClassification& cls = session.classification();
  // The interiors filled backwards (as other ranks would, in any order).
  std::vector<CadVolumeInterior> interiors;
  for (std::size_t k = surface.volumes.size(); k-- > 0;)
    interiors.push_back(sweep_volume_interior(s, cls, surface.volumes[k]));
  {
    CadGroupSurface short_one = surface;
    std::vector<CadVolumeInterior> two(interiors.begin(), interiors.begin() + 2);
    EXPECT_THROW(assemble_cad_group(std::move(short_one), std::move(two), cls), Error) << "a volume missing";
  }
  const CadSweepResult joined = assemble_cad_group(std::move(surface), std::move(interiors), cls);
  EXPECT_EQ(joined.mesh.nodes, whole.mesh.nodes);
  EXPECT_EQ(joined.mesh.hexes, whole.mesh.hexes);
  EXPECT_EQ(joined.mesh.layer, whole.mesh.layer);
  EXPECT_EQ(joined.mesh.block, whole.mesh.block);
  EXPECT_EQ(joined.surface_face, whole.surface_face);
  ASSERT_EQ(joined.mesh.surfaces.size(), whole.mesh.surfaces.size());
  for (std::size_t k = 0; k < joined.mesh.surfaces.size(); ++k) {
    EXPECT_EQ(joined.mesh.surfaces[k].name, whole.mesh.surfaces[k].name);
    EXPECT_EQ(joined.mesh.surfaces[k].quads, whole.mesh.surfaces[k].quads);
    EXPECT_EQ(joined.mesh.surfaces[k].hex, whole.mesh.surfaces[k].hex);
  }
  ASSERT_EQ(joined.mesh.cell_fields.size(), 1u);
  EXPECT_EQ(joined.mesh.cell_fields[0].values, whole.mesh.cell_fields[0].values);
  ASSERT_EQ(joined.volumes.size(), whole.volumes.size());
  for (std::size_t v = 0; v < joined.volumes.size(); ++v) {
    EXPECT_EQ(joined.volumes[v].worst_hex, whole.volumes[v].worst_hex) << v;
    EXPECT_EQ(joined.volumes[v].min_scaled_jacobian, whole.volumes[v].min_scaled_jacobian) << v;
    EXPECT_EQ(joined.volumes[v].notes, whole.volumes[v].notes) << v;
  }
  // A volume's data that do not fit together are refused, not read out of range.
  CadVolumeSurface broken = session.sweep_group_surfaces(0).volumes[1];
  broken.rings.pop_back();
  EXPECT_THROW(sweep_volume_interior(s, cls, broken), Error);
}

#endif

}  // namespace
}  // namespace rigidsweep

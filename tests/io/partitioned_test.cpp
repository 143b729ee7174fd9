// Partitioned output (io/partitioned.hpp): split_mesh's parts, the file names, the two-phase write,
// and .pvtu round trips through the project's own reader. Other readers: tests/io/readback_parts.py.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <set>
#include <tuple>

#include "io_test_util.hpp"

namespace {

using namespace rstest;

template <class E>
void expect_error(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << "\n  lacks: " << p;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "another exception: " << e.what();
  }
}

/// An irregular assignment: parts interleave, so parts touch along many faces and edges.
std::vector<int> scattered_parts(const HexMesh& m, int n) {
  std::vector<int> p(m.hexes.size());
  for (std::size_t e = 0; e < p.size(); ++e)
    p[e] = static_cast<int>((e * 7 + e / 5) % static_cast<std::size_t>(n));
  return p;
}

std::vector<fs::path> files_in(const fs::path& d) {
  std::vector<fs::path> r;
  for (const auto& e : fs::directory_iterator(d)) r.push_back(e.path().filename());
  std::sort(r.begin(), r.end());
  return r;
}

/// A face group as a set of (hex, local face, quad) for order-free comparison.
std::set<std::tuple<Index, int, Quad>> sides(const FaceGroup& g) {
  std::set<std::tuple<Index, int, Quad>> s;
  for (std::size_t i = 0; i < g.quads.size(); ++i) s.emplace(g.hex[i], g.local_face[i], g.quads[i]);
  return s;
}

void expect_same_mesh(const HexMesh& a, const HexMesh& b) {
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.hexes, b.hexes);
  EXPECT_EQ(a.layer, b.layer);
  EXPECT_EQ(a.block, b.block);
  EXPECT_EQ(a.block_names, b.block_names);
  ASSERT_EQ(a.cell_fields.size(), b.cell_fields.size());
  for (std::size_t k = 0; k < a.cell_fields.size(); ++k) {
    EXPECT_EQ(a.cell_fields[k].name, b.cell_fields[k].name);
    EXPECT_EQ(a.cell_fields[k].values, b.cell_fields[k].values);
  }
  ASSERT_EQ(a.surfaces.size(), b.surfaces.size());
  for (std::size_t g = 0; g < a.surfaces.size(); ++g) {
    EXPECT_EQ(a.surfaces[g].name, b.surfaces[g].name);
    EXPECT_EQ(sides(a.surfaces[g]), sides(b.surfaces[g])) << a.surfaces[g].name;
  }
}

TEST(SplitMesh, EveryHexInExactlyOnePartWithItsNodes) {
  const HexMesh m = two_block_box(6, 5, 4);
  const int n = 4;
  const std::vector<int> part_of = scattered_parts(m, n);
  const std::vector<MeshPart> parts = split_mesh(m, part_of, n);
  ASSERT_EQ(parts.size(), 4u);
  std::vector<int> seen(m.hexes.size(), 0);
  for (const MeshPart& p : parts) {
    EXPECT_EQ(p.n_parts, n);
    EXPECT_EQ(p.n_global_nodes, m.n_nodes());
    EXPECT_EQ(p.n_global_hexes, m.n_hexes());
    EXPECT_EQ(p.n_global_blocks, 2);
    ASSERT_EQ(p.global_hex.size(), p.mesh.hexes.size());
    ASSERT_EQ(p.global_node.size(), p.mesh.nodes.size());
    EXPECT_TRUE(std::is_sorted(p.global_node.begin(), p.global_node.end()));
    EXPECT_TRUE(std::adjacent_find(p.global_node.begin(), p.global_node.end()) == p.global_node.end());
    std::set<Index> used;
    for (std::size_t e = 0; e < p.mesh.hexes.size(); ++e) {
      const auto g = static_cast<std::size_t>(p.global_hex[e]);
      ++seen[g];
      EXPECT_EQ(part_of[g], p.part);
      for (std::size_t k = 0; k < 8; ++k) {
        const Index v = p.mesh.hexes[e][k];
        used.insert(v);
        EXPECT_EQ(p.global_node[static_cast<std::size_t>(v)], m.hexes[g][k]);
      }
      EXPECT_EQ(p.mesh.layer[e], m.layer[g]);
      EXPECT_EQ(p.mesh.block[e], m.block[g]);
      EXPECT_EQ(p.mesh.cell_fields[0].values[e], m.cell_fields[0].values[g]);
    }
    EXPECT_EQ(used.size(), p.mesh.nodes.size()) << "a local node no hex uses";
    for (std::size_t v = 0; v < p.mesh.nodes.size(); ++v)
      EXPECT_EQ(p.mesh.nodes[v], m.nodes[static_cast<std::size_t>(p.global_node[v])]);
    EXPECT_EQ(p.mesh.block_names, m.block_names);
  }
  for (int s : seen) EXPECT_EQ(s, 1);
}

TEST(SplitMesh, SharedNodesAreSymmetricAndComplete) {
  const HexMesh m = two_block_box(5, 4, 3);
  const int n = 3;
  const std::vector<MeshPart> parts = split_mesh(m, scattered_parts(m, n), n);
  // node -> parts using it, from the hexes directly
  std::map<std::int64_t, std::set<int>> users;
  for (const MeshPart& p : parts)
    for (std::int64_t g : p.global_node) users[g].insert(p.part);
  std::set<std::tuple<std::int64_t, int, int>> listed;  // (global node, part, other)
  for (const MeshPart& p : parts)
    for (const auto& [v, other] : p.shared_nodes) {
      EXPECT_NE(other, p.part);
      listed.emplace(p.global_node[static_cast<std::size_t>(v)], p.part, other);
    }
  std::size_t expected = 0;
  for (const auto& [g, ps] : users)
    for (int a : ps)
      for (int b : ps)
        if (a != b) {
          ++expected;
          EXPECT_TRUE(listed.count({g, a, b})) << "node " << g << " of parts " << a << ", " << b;
        }
  EXPECT_EQ(listed.size(), expected);
  EXPECT_GT(expected, 0u);
  for (const auto& [g, a, b] : listed) EXPECT_TRUE(listed.count({g, b, a}));
}

TEST(SplitMesh, GroupsAndNodeSetsAreRestricted) {
  const HexMesh m = two_block_box(6, 4, 3);
  const std::vector<MeshPart> parts = split_mesh(m, scattered_parts(m, 3), 3);
  for (std::size_t g = 0; g < m.surfaces.size(); ++g) {
    std::set<std::tuple<Index, int, Quad>> joined;
    for (const MeshPart& p : parts) {
      ASSERT_EQ(p.mesh.surfaces.size(), m.surfaces.size());
      const FaceGroup& fg = p.mesh.surfaces[g];
      EXPECT_EQ(fg.name, m.surfaces[g].name);
      for (std::size_t i = 0; i < fg.quads.size(); ++i) {
        const Index h = fg.hex[i];
        // the quad is the local face of its (local) hex
        for (std::size_t c = 0; c < 4; ++c)
          EXPECT_EQ(fg.quads[i][c], p.mesh.hexes[static_cast<std::size_t>(h)][static_cast<std::size_t>(
                                        hex_local_faces[static_cast<std::size_t>(fg.local_face[i])][c])]);
        Quad q{};
        for (std::size_t c = 0; c < 4; ++c)
          q[c] = static_cast<Index>(p.global_node[static_cast<std::size_t>(fg.quads[i][c])]);
        EXPECT_TRUE(
            joined.emplace(static_cast<Index>(p.global_hex[static_cast<std::size_t>(h)]), fg.local_face[i], q)
                .second);
      }
    }
    EXPECT_EQ(joined, sides(m.surfaces[g])) << m.surfaces[g].name;
  }
  std::set<std::int64_t> corner;
  for (const MeshPart& p : parts)
    for (Index v : p.mesh.node_sets.at(0).nodes) corner.insert(p.global_node[static_cast<std::size_t>(v)]);
  EXPECT_EQ(corner, (std::set<std::int64_t>(m.node_sets[0].nodes.begin(), m.node_sets[0].nodes.end())));
}

TEST(SplitMesh, RefusesBadPartIds) {
  const HexMesh m = hex_box(2, 2, 2);
  std::vector<int> p(m.hexes.size(), 0);
  EXPECT_THROW(split_mesh(m, std::vector<int>(3, 0), 2), InvalidInputError);
  p[3] = 2;
  EXPECT_THROW(split_mesh(m, p, 2), InvalidInputError);
  p[3] = -1;
  EXPECT_THROW(split_mesh(m, p, 2), InvalidInputError);
  EXPECT_THROW(split_mesh(m, std::vector<int>(m.hexes.size(), 0), 0), InvalidInputError);
  // A part may hold nothing.
  const auto parts = split_mesh(m, std::vector<int>(m.hexes.size(), 1), 3);
  EXPECT_TRUE(parts[0].mesh.hexes.empty());
  EXPECT_TRUE(parts[0].mesh.nodes.empty());
  EXPECT_EQ(parts[1].mesh.nodes.size(), m.nodes.size());
  EXPECT_TRUE(parts[1].shared_nodes.empty());
}

TEST(PartPaths, NamesAsParaViewGmshAndNemesisToolsExpect) {
  EXPECT_EQ(part_paths("d/out.pvtu", 2, 4), std::vector<fs::path>{"d/out_2.vtu"});
  EXPECT_EQ(part_paths("d/out.pvtu", -1, 4), std::vector<fs::path>{"d/out.pvtu"});
  EXPECT_EQ(part_paths("out.msh", 0, 4), std::vector<fs::path>{"out_1.msh"});
  EXPECT_TRUE(part_paths("out.msh", -1, 4).empty());
  EXPECT_EQ(part_paths("r/out.exo", 3, 4), std::vector<fs::path>{"r/out.exo.4.3"});
  EXPECT_EQ(part_paths("out.exo", 3, 12), std::vector<fs::path>{"out.exo.12.03"});
  EXPECT_EQ(part_paths("out.e", 7, 100), std::vector<fs::path>{"out.e.100.007"});
  EXPECT_TRUE(part_paths("out.exo", -1, 4).empty());
  EXPECT_THROW(part_paths("out.vtu", 0, 2), InvalidInputError);
  EXPECT_THROW(part_paths("out.pvtu", 2, 2), InvalidInputError);
}

TEST(Partitioned, PvtuRoundTripsThroughTheProjectsReader) {
  const HexMesh m = two_block_box(6, 4, 3);
  const std::vector<MeshPart> parts = split_mesh(m, scattered_parts(m, 3), 3);
  const fs::path d = temp_dir("pvtu_round_trip");
  for (VtuEncoding enc : {VtuEncoding::ascii, VtuEncoding::binary, VtuEncoding::appended}) {
    for (bool z : {false, true}) {
      if (enc == VtuEncoding::ascii && z) continue;
      MeshWriteOptions o;
      o.vtu_encoding = enc;
      o.compress = z;
      const fs::path out = d / fmt::format("m{}{}.pvtu", static_cast<int>(enc), z ? "z" : "");
      write_partitioned(out, parts, o);
      for (int p = 0; p < 3; ++p) EXPECT_TRUE(fs::exists(part_paths(out, p, 3)[0]));
      const HexMesh back = read_hex_mesh(out);
      expect_same_mesh(back, m);
      // each piece is an ordinary .vtu of its part
      const HexMesh piece = read_hex_mesh(part_paths(out, 1, 3)[0]);
      EXPECT_EQ(piece.hexes, parts[1].mesh.hexes);
      EXPECT_EQ(piece.nodes, parts[1].mesh.nodes);
    }
  }
  // write_hex_mesh(.pvtu): one piece beside its master
  write_hex_mesh(d / "one.pvtu", m);
  EXPECT_TRUE(fs::exists(d / "one_0.vtu"));
  expect_same_mesh(read_hex_mesh(d / "one.pvtu"), m);
}

TEST(Partitioned, PvtuWithoutGlobalIdsConcatenatesThePieces) {
  const fs::path d = temp_dir("pvtu_concat");
  const HexMesh a = hex_box(2, 2, 1), b = hex_box(3, 1, 2);
  write_hex_mesh(d / "a.vtu", a);
  write_hex_mesh(d / "b.vtu", b);
  write_file(
      d / "m.pvtu",
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\">\n"
      "<PUnstructuredGrid GhostLevel=\"0\">\n<PCellData>\n"
      "<PDataArray type=\"Int32\" Name=\"layer\"/><PDataArray type=\"Int32\" Name=\"block\"/>\n"
      "<PDataArray type=\"Float64\" Name=\"quality\"/><PDataArray type=\"Int32\" Name=\"face_group\"/>\n"
      "</PCellData>\n<PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n"
      "<Piece Source=\"a.vtu\"/>\n<Piece Source=\"b.vtu\"/>\n</PUnstructuredGrid>\n</VTKFile>\n");
  const HexMesh m = read_hex_mesh(d / "m.pvtu");
  EXPECT_EQ(m.nodes.size(), a.nodes.size() + b.nodes.size());
  EXPECT_EQ(m.hexes.size(), a.hexes.size() + b.hexes.size());
  EXPECT_EQ(m.hexes.back()[7], b.hexes.back()[7] + a.n_nodes());
  EXPECT_EQ(m.surfaces.at(0).quads.size(), a.surfaces[0].quads.size() + b.surfaces[0].quads.size());
}

/// A .pvtu over the pieces of a two-part split, rewritten by `edit`.
fs::path bad_pvtu(const std::string& name, const std::function<void(const fs::path&)>& edit) {
  const fs::path d = temp_dir(name);
  const HexMesh m = hex_box(4, 2, 2);
  std::vector<int> p(m.hexes.size());
  for (std::size_t e = 0; e < p.size(); ++e) p[e] = static_cast<int>(e % 4) / 2;
  write_partitioned(d / "m.pvtu", split_mesh(m, p, 2));
  edit(d);
  return d / "m.pvtu";
}

void replace_in(const fs::path& f, const std::string& from, const std::string& to) {
  std::string s = read_file(f);
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
  write_file(f, s);
}

TEST(Partitioned, BadPvtuInputIsNamed) {
  // a missing piece: an I/O error naming the master's line and the piece
  {
    const fs::path f = bad_pvtu("pvtu_missing", [](const fs::path& d) { fs::remove(d / "m_1.vtu"); });
    expect_error<IoError>([&] { read_hex_mesh(f); }, {"m.pvtu:", "m_1.vtu", "does not exist"});
  }
  // the master lists an array the piece lacks
  {
    const fs::path f = bad_pvtu("pvtu_unlisted", [](const fs::path& d) {
      replace_in(d / "m.pvtu", "<PDataArray type=\"Int32\" Name=\"layer\"/>",
                 "<PDataArray type=\"Int32\" Name=\"layer\"/><PDataArray type=\"Int32\" Name=\"pressure\"/>");
    });
    expect_error<ParseError>([&] { read_hex_mesh(f); },
                             {"m_0.vtu", "'pressure'", "m.pvtu", "not in this piece"});
  }
  // a piece with an array the master does not list
  {
    const fs::path f = bad_pvtu("pvtu_extra", [](const fs::path& d) {
      replace_in(d / "m.pvtu", "<PDataArray type=\"Float64\" Name=\"quality\"/>", "");
    });
    expect_error<ParseError>([&] { read_hex_mesh(f); }, {"m_0.vtu", "'quality'", "does not list"});
  }
  // a shared node whose coordinates differ between pieces
  {
    const fs::path f = bad_pvtu("pvtu_moved", [](const fs::path& d) {
      // the first point of piece 1 is shared with piece 0 (global node 2): move it
      std::string s = read_file(d / "m_1.vtu");
      const auto at = s.find("<DataArray type=\"Float64\" Name=\"Points\"");
      const auto b = s.find('\n', at) + 1;
      s.replace(b, s.find('\n', b) - b, "          9 9 9");
      write_file(d / "m_1.vtu", s);
    });
    expect_error<ParseError>([&] { read_hex_mesh(f); }, {"m_1.vtu", "GlobalNodeId 2", "m_0.vtu"});
  }
  // not a .pvtu, and no pieces
  {
    const fs::path d = temp_dir("pvtu_not");
    write_file(d / "a.pvtu", "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\">\n</VTKFile>\n");
    expect_error<ParseError>([&] { read_hex_mesh(d / "a.pvtu"); }, {"a.pvtu:2", "UnstructuredGrid"});
    write_file(d / "b.pvtu",
               "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid>\n</PUnstructuredGrid></VTKFile>\n");
    expect_error<ParseError>([&] { read_hex_mesh(d / "b.pvtu"); }, {"b.pvtu", "no <Piece"});
    write_file(d / "c.pvtu",
               "<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid>\n<Piece/>\n</PUnstructuredGrid>\n");
    expect_error<ParseError>([&] { read_hex_mesh(d / "c.pvtu"); }, {"c.pvtu:2", "Source"});
  }
}

TEST(Partitioned, StagingIsTwoPhase) {
  const HexMesh m = two_block_box(4, 2, 2);
  const std::vector<MeshPart> parts = split_mesh(m, scattered_parts(m, 2), 2);
  for (const char* name : {"s.pvtu", "s.msh", "s.exo"}) {
    if (std::string(name) == "s.exo" && !has_exodus_support()) continue;
    const fs::path d = temp_dir(fmt::format("staging_{}", name));
    {
      StagedFiles a = stage_part(d / name, parts[0]);
      StagedFiles b = stage_part(d / name, parts[1]);
      a.append(stage_master(d / name, parts[0]));
      EXPECT_EQ(a.targets().size(), std::string(name) == "s.pvtu" ? 2u : 1u);
      for (const fs::path& t : a.targets()) EXPECT_FALSE(fs::exists(t)) << t;
      for (const fs::path& t : a.temporaries()) EXPECT_TRUE(fs::exists(t)) << t;
      // destroyed without commit: nothing stays
    }
    EXPECT_TRUE(files_in(d).empty()) << name;
    {
      StagedFiles a = stage_part(d / name, parts[0]);
      a.append(stage_part(d / name, parts[1]));
      a.append(stage_master(d / name, parts[0]));
      StagedFiles moved = std::move(a);
      moved.commit();
      moved.commit();  // nothing left to do
    }
    std::vector<fs::path> want;
    for (int p = 0; p < 2; ++p) want.push_back(part_paths(d / name, p, 2)[0].filename());
    for (const fs::path& f : part_paths(d / name, -1, 2)) want.push_back(f.filename());
    std::sort(want.begin(), want.end());
    EXPECT_EQ(files_in(d), want) << name;
  }
}

TEST(Partitioned, AFailingStageLeavesNothingAndKeepsPreviousFiles) {
  const HexMesh m = two_block_box(4, 2, 2);
  std::vector<MeshPart> parts = split_mesh(m, scattered_parts(m, 3), 3);
  const fs::path d = temp_dir("failing_stage");
  write_file(d / "f_0.vtu", "previous piece");
  write_file(d / "f.pvtu", "previous master");
  parts[2].global_node.pop_back();  // an inconsistent last part
  expect_error<InvalidInputError>([&] { write_partitioned(d / "f.pvtu", parts); }, {"part 2"});
  EXPECT_EQ(files_in(d), (std::vector<fs::path>{"f.pvtu", "f_0.vtu"}));
  EXPECT_EQ(read_file(d / "f_0.vtu"), "previous piece");
  EXPECT_EQ(read_file(d / "f.pvtu"), "previous master");
  // a missing folder is an I/O error before anything is written
  expect_error<IoError>([&] { stage_part(d / "no" / "x.msh", parts[0]); }, {"does not exist"});
  // partitioned MSH is 4.1 only
  MeshWriteOptions v22;
  v22.msh_version = 22;
  expect_error<InvalidInputError>([&] { stage_part(d / "x.msh", parts[0], v22); }, {"4.1"});
  EXPECT_EQ(files_in(d), (std::vector<fs::path>{"f.pvtu", "f_0.vtu"}));
  // an unknown extension
  expect_error<InvalidInputError>([&] { stage_part(d / "x.vtu", parts[0]); }, {".pvtu", ".msh", ".exo"});
  if (!has_exodus_support())
    expect_error<InvalidInputError>([&] { stage_part(d / "x.exo", parts[0]); }, {"no Exodus II support"});
}

TEST(Partitioned, AnEmptyPartIsWrittenAndReadBack) {
  const HexMesh m = two_block_box(4, 2, 2);
  std::vector<int> p(m.hexes.size());
  for (std::size_t e = 0; e < p.size(); ++e) p[e] = e % 2 == 0 ? 0 : 2;  // part 1 holds nothing
  const std::vector<MeshPart> parts = split_mesh(m, p, 3);
  ASSERT_TRUE(parts[1].mesh.hexes.empty());
  const fs::path d = temp_dir("empty_part");
  write_partitioned(d / "e.pvtu", parts);
  expect_same_mesh(read_hex_mesh(d / "e.pvtu"), m);
  write_partitioned(d / "e.msh", parts);
  EXPECT_TRUE(fs::exists(d / "e_2.msh"));
  if (has_exodus_support()) {
    write_partitioned(d / "e.exo", parts);
    EXPECT_TRUE(fs::exists(d / "e.exo.3.1"));
  }
}

TEST(Partitioned, MshPiecesCarryGlobalTagsAndPartitionEntities) {
  const HexMesh m = two_block_box(4, 2, 2);
  const std::vector<MeshPart> parts = split_mesh(m, scattered_parts(m, 2), 2);
  const fs::path d = temp_dir("msh_pieces");
  write_partitioned(d / "p.msh", parts);
  const std::string s = read_file(d / "p_2.msh");
  EXPECT_NE(s.find("$PartitionedEntities\n2\n0\n"), std::string::npos);
  // The project's own reader reads a piece as an ordinary mesh with the global tags.
  const HexMesh piece = read_hex_mesh(d / "p_2.msh");
  EXPECT_EQ(piece.hexes.size(), parts[1].mesh.hexes.size());
  EXPECT_EQ(piece.nodes, parts[1].mesh.nodes);
}

}  // namespace

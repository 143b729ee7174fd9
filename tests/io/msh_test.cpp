#include <fmt/format.h>

#include <rigidsweep/io/mesh_io.hpp>

#include "io_test_util.hpp"

namespace {

using namespace rstest;

struct MshVariant {
  int version;
  bool binary;
  std::string label() const { return std::to_string(version) + (binary ? "b" : "a"); }
};

class MshPlanar : public ::testing::TestWithParam<MshVariant> {};

TEST_P(MshPlanar, RoundTripKeepsPointsFacesAndTags) {
  const MshVariant v = GetParam();
  const fs::path d = temp_dir("msh_planar_" + v.label());
  MeshWriteOptions o;
  o.msh_version = v.version;
  o.binary = v.binary;
  int k = 0;
  for (PolyMesh2 mesh : {tri_grid(4, 3), quad_grid(3, 5), mixed_grid(5, 4)}) {
    for (bool tags : {false, true}) {
      if (tags) add_sparse_ids(mesh);
      const fs::path p = d / fmt::format("m{}.msh", k++);
      write_poly_mesh(p, mesh, o);
      const PolyMesh2 back = read_poly_mesh(p);
      EXPECT_TRUE(back == mesh) << p;
      EXPECT_EQ(back.point_ids, mesh.point_ids);
      EXPECT_EQ(back.face_ids, mesh.face_ids);
      if (tags) {
        EXPECT_FALSE(back.point_ids.empty());
      }
    }
  }
}

TEST_P(MshPlanar, HexRoundTripKeepsGroupsAndElementData) {
  const MshVariant v = GetParam();
  const fs::path d = temp_dir("msh_hex_" + v.label());
  MeshWriteOptions o;
  o.msh_version = v.version;
  o.binary = v.binary;
  HexMesh m = hex_box(3, 2, 4);
  m.volume_name = "solid";
  m.surfaces.push_back({"empty_group", {}, {}, {}});
  const fs::path p = d / "hex.msh";
  write_hex_mesh(p, m, o);
  const HexMesh back = read_hex_mesh(p);
  // hex_box has two blocks: each is a physical volume (block_0, block_1) and volume_name is not
  // written (tests/io/blocks_test.cpp has the single-volume case).
  m.volume_name = "volume";
  if (v.version == 22) {
    // 2.2 output has no element data (meshio cannot read it there); blocks ride on the elementary tags
    m.layer.clear();
    m.cell_fields.clear();
  }
  expect_hex_equal(m, back, false);
  EXPECT_TRUE(back.node_sets.empty()) << "node sets have no place in MSH";
}

INSTANTIATE_TEST_SUITE_P(Versions, MshPlanar,
                         ::testing::Values(MshVariant{41, false}, MshVariant{41, true}, MshVariant{22, false},
                                           MshVariant{22, true}),
                         [](const auto& test) { return "v" + test.param.label(); });

TEST(Msh, AllFourEncodingsDescribeTheSameMesh) {
  const fs::path d = temp_dir("msh_same");
  PolyMesh2 mesh = mixed_grid(6, 3);
  add_sparse_ids(mesh);
  std::vector<PolyMesh2> back;
  for (const MshVariant v :
       {MshVariant{41, false}, MshVariant{41, true}, MshVariant{22, false}, MshVariant{22, true}}) {
    MeshWriteOptions o;
    o.msh_version = v.version;
    o.binary = v.binary;
    const fs::path p = d / (v.label() + ".msh");
    write_poly_mesh(p, mesh, o);
    const std::string text = read_file(p);
    EXPECT_EQ(text.rfind(v.version == 41 ? "$MeshFormat\n4.1 " : "$MeshFormat\n2.2 ", 0), 0u);
    EXPECT_NE(text.find(v.binary ? " 1 8\n" : " 0 8\n"), std::string::npos);
    back.push_back(read_poly_mesh(p));
  }
  for (std::size_t i = 1; i < back.size(); ++i) EXPECT_TRUE(back[i] == back[0]) << i;
  EXPECT_TRUE(back[0] == mesh);
}

/// A small binary MSH 2.2 file as a machine of the other byte order writes it.
std::string swapped_msh22() {
  const bool s = true;
  std::string f = "$MeshFormat\n2.2 1 8\n";
  put<std::int32_t>(f, 1, s);
  f += "\n$EndMeshFormat\n$Nodes\n5\n";
  const double xy[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 0.5}};
  const int tags[5] = {10, 20, 30, 40, 55};
  for (int i = 0; i < 5; ++i) {
    put<std::int32_t>(f, tags[i], s);
    put<double>(f, xy[i][0], s);
    put<double>(f, xy[i][1], s);
    put<double>(f, 0.25, s);
  }
  f += "\n$EndNodes\n$Elements\n3\n";
  // a line (skipped), a quad, a triangle
  for (int v : {1, 1, 2}) put<std::int32_t>(f, v, s);
  for (int v : {7, 0, 1, 10, 20}) put<std::int32_t>(f, v, s);
  for (int v : {3, 1, 2}) put<std::int32_t>(f, v, s);
  for (int v : {8, 0, 1, 10, 20, 30, 40}) put<std::int32_t>(f, v, s);
  for (int v : {2, 1, 2}) put<std::int32_t>(f, v, s);
  for (int v : {9, 0, 1, 20, 55, 30}) put<std::int32_t>(f, v, s);
  f += "\n$EndElements\n";
  return f;
}

/// The same mesh in binary MSH 4.1, other byte order.
std::string swapped_msh41() {
  const bool s = true;
  std::string f = "$MeshFormat\n4.1 1 8\n";
  put<std::int32_t>(f, 1, s);
  f += "\n$EndMeshFormat\n$Nodes\n";
  for (std::uint64_t v : {1, 5, 10, 55}) put<std::uint64_t>(f, v, s);
  for (int v : {2, 1, 0}) put<std::int32_t>(f, v, s);
  put<std::uint64_t>(f, 5, s);
  for (std::uint64_t t : {10, 20, 30, 40, 55}) put<std::uint64_t>(f, t, s);
  const double xy[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 0.5}};
  for (const auto& p : xy) {
    put<double>(f, p[0], s);
    put<double>(f, p[1], s);
    put<double>(f, 0.25, s);
  }
  f += "\n$EndNodes\n$Elements\n";
  for (std::uint64_t v : {2, 2, 8, 9}) put<std::uint64_t>(f, v, s);
  for (int v : {2, 1, 3}) put<std::int32_t>(f, v, s);
  put<std::uint64_t>(f, 1, s);
  for (std::uint64_t v : {8, 10, 20, 30, 40}) put<std::uint64_t>(f, v, s);
  for (int v : {2, 1, 2}) put<std::int32_t>(f, v, s);
  put<std::uint64_t>(f, 1, s);
  for (std::uint64_t v : {9, 20, 55, 30}) put<std::uint64_t>(f, v, s);
  f += "\n$EndElements\n";
  return f;
}

TEST(Msh, ReadsBinaryFilesOfTheOtherByteOrder) {
  const fs::path d = temp_dir("msh_swapped");
  for (const auto& [name, bytes] :
       {std::pair{"s22.msh", swapped_msh22()}, std::pair{"s41.msh", swapped_msh41()}}) {
    const fs::path p = d / name;
    write_file(p, bytes);
    const PolyMesh2 m = read_poly_mesh(p);
    ASSERT_EQ(m.n_vertices(), 5) << name;
    ASSERT_EQ(m.n_faces(), 2) << name;
    EXPECT_EQ(m.faces[0], Face::quad(0, 1, 2, 3)) << name;
    EXPECT_EQ(m.faces[1], Face::tri(1, 4, 2)) << name;
    EXPECT_EQ(m.points[4], Vec2(2, 0.5));
    EXPECT_EQ(m.point_ids, (std::vector<std::int64_t>{10, 20, 30, 40, 55}));
    EXPECT_EQ(m.face_ids, (std::vector<std::int64_t>{8, 9}));
  }
}

TEST(Msh, ReadsGmshStyleAsciiWithEntitiesPhysicalNamesAndUnknownSections) {
  const fs::path d = temp_dir("msh_gmshstyle");
  const fs::path p = d / "g.msh";
  write_file(p,
             "$MeshFormat\r\n4.1 0 8\r\n$EndMeshFormat\r\n$PhysicalNames\r\n1\r\n2 7 \"my "
             "plate\"\r\n$EndPhysicalNames\r\n"
             "$Entities\r\n1 0 1 0\r\n1 0 0 0 0\r\n3 0 0 0 1 1 0 1 7 0\r\n$EndEntities\r\n"
             "$Nodes\r\n2 4 1 4\r\n0 1 0 1\r\n1\r\n0 0 0\r\n2 3 1 3\r\n2\r\n3\r\n4\r\n1 0 0 0.5 0\r\n1 1 0 "
             "0.5 0.5\r\n"
             "0 1 0 0 0.5\r\n$EndNodes\r\n$Elements\r\n2 3 1 3\r\n0 1 15 1\r\n1 1\r\n2 3 2 2\r\n2 1 2 3\r\n3 "
             "1 3 4\r\n"
             "$EndElements\r\n$Periodic\r\n0\r\n$EndPeriodic\r\n$"
             "NodeData\r\n1\r\n\"u\"\r\n1\r\n0\r\n3\r\n0\r\n1\r\n1\r\n"
             "1 2.5\r\n$EndNodeData\r\n");
  const PolyMesh2 m = read_poly_mesh(p);
  ASSERT_EQ(m.n_vertices(), 4);
  ASSERT_EQ(m.n_faces(), 2);
  EXPECT_EQ(m.faces[1], Face::tri(0, 2, 3));
  EXPECT_TRUE(m.point_ids.empty()) << "tags 1..n in order mean the same as no tags";
  EXPECT_EQ(m.face_ids, (std::vector<std::int64_t>{2, 3}));
}

TEST(Msh, HexReaderMatchesQuadsToHexFacesInAForeignFile) {
  // Two hexes side by side, written as another tool would (2.2, quads with their own orientation).
  const fs::path d = temp_dir("msh_hexforeign");
  const fs::path p = d / "two.msh";
  std::string t =
      "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n3\n2 1 \"bottom\"\n2 2 \"right\"\n3 9 \"part\"\n"
      "$EndPhysicalNames\n$Nodes\n12\n";
  int tag = 1;
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 3; ++i) t += fmt::format("{} {} {} {}\n", tag++, i, j, k);
    }
  }
  t += "$EndNodes\n$Elements\n5\n";
  t += "1 5 2 9 1 1 2 5 4 7 8 11 10\n2 5 2 9 2 2 3 6 5 8 9 12 11\n";
  t += "3 3 2 1 5 1 4 5 2\n4 3 2 1 5 2 5 6 3\n5 3 2 2 6 3 6 12 9\n$EndElements\n";
  write_file(p, t);
  const HexMesh m = read_hex_mesh(p);
  ASSERT_EQ(m.n_hexes(), 2);
  EXPECT_EQ(m.volume_name, "part");
  EXPECT_EQ(m.block, (std::vector<Index>{0, 1})) << "two elementary volumes become two blocks";
  ASSERT_EQ(m.surfaces.size(), 2u);
  EXPECT_EQ(m.surfaces[0].name, "bottom");
  EXPECT_EQ(m.surfaces[0].hex, (std::vector<Index>{0, 1}));
  EXPECT_EQ(m.surfaces[0].local_face, (std::vector<int>{4, 4}));
  EXPECT_EQ(m.surfaces[1].hex, (std::vector<Index>{1}));
  EXPECT_EQ(m.surfaces[1].local_face, (std::vector<int>{1}));
  EXPECT_EQ(m.surfaces[1].quads[0], (Quad{2, 5, 11, 8}));
}

TEST(Msh, MalformedInputsNameTheLine) {
  const fs::path d = temp_dir("msh_bad");
  auto bad = [&](const std::string& text, std::int64_t line, const std::string& needle, bool hex = false) {
    const fs::path p = d / "bad.msh";
    write_file(p, text);
    expect_parse_error([&] { hex ? (void)read_hex_mesh(p) : (void)read_poly_mesh(p); }, line, needle);
  };
  const std::string head = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";              // lines 1-3
  const std::string nodes = "$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n";  // lines 4-9
  bad(head + nodes + "$Elements\n1\n1 2 2 0 1 1 2 4\n$EndElements\n", 12, "node 4, which is not defined");
  bad(head + nodes + "$Elements\n1\n1 4 2 0 1 1 2 3 3\n$EndElements\n", 12, "volume element");
  bad(head + nodes + "$Elements\n1\n1 9 2 0 1 1 2 3 1 2 3\n$EndElements\n", 12, "6-node triangle");
  bad(head + nodes + "$Elements\n1\n1 99 2 0 1 1 2 3\n$EndElements\n", 12, "unknown type 99");
  bad(head + nodes + "$Elements\n2\n1 2 2 0 1 1 2 3\n", 12, "end of file");
  bad(head + "$Nodes\n3\n1 0 0 0\n2 1 x 0\n", 7, "found 'x'");
  bad(head + "$Nodes\n3\n1 0 0 0\n2 1 nan 0\n", 7, "not finite");
  bad(head + "$Nodes\n3\n1 0 0 0\n2 1 0 0\n2 0 1 0\n$EndNodes\n", 8, "tag 2 appears twice");
  bad(head +
          "$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0.1\n$EndNodes\n$Elements\n1\n1 2 2 0 1 1 2 3\n$EndElements\n",
      8, "vertex 2 (tag 3) has z");
  bad(head + "$Nodes\n2\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n", 8, "expected '$EndNodes'");
  bad(head + "$Nodes\n1000000000000\n$EndNodes\n", 5, "[0, 2147483647]");
  bad(head + "$Nodes\n100000000\n1 0 0 0\n$EndNodes\n", 7, "found '$EndNodes'");
  bad(head + "$Nodes\n1\n0 0 0 0\n$EndNodes\n", 6, "tags must be positive");
  bad(head + "$Elements\n0\n$EndElements\n", 4, "before $Nodes");
  bad(head + nodes + "$Elements\n0\n$EndElements\n", 0, "no triangles");
  bad(head + nodes, 0, "no $Elements");
  bad("$MeshFormat\n3.0 0 8\n$EndMeshFormat\n", 2, "version 3.0 is not supported");
  bad("$MeshFormat\n2.2 2 8\n$EndMeshFormat\n", 2, "file type");
  bad("$NOD\n3\n", 1, "version 1");
  bad("hello\n", 1, "not a Gmsh MSH file");
  bad(head + "$Comments\nno end\n", 4, "has no $EndComments");
  bad(head + nodes + "garbage\n", 10, "expected a section name");
  bad("$MeshFormat\n2.2 1 8\n\x01\x02\x03\x04\n$EndMeshFormat\n", 3, "endianness");
  bad("\n\n   \n", 0, "only blanks");
  bad("", 0, "empty");
  // 4.1 specifics
  const std::string h41 = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n";
  bad(h41 + "$Nodes\n1 3 1 3\n2 1 0 4\n1\n2\n0 0 0\n1 0 0\n$EndNodes\n", 6,
      "more nodes than the 3 announced");
  bad(h41 +
          "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n$EndNodes\n$Elements\n1 1 1 1\n3 1 2 1\n1 "
          "1 2 3\n"
          "$EndElements\n",
      16, "dimension 3 holds 3-node triangle");
  bad(h41 +
          "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n$EndNodes\n$Elements\n1 1 1 1\n3 1 5 1\n"
          "1 1 2 3 1 2 3 1 2\n$EndElements\n",
      17, "volume element (8-node hexahedron)");
  bad(h41 +
          "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n$EndNodes\n$Elements\n1 1 1 1\n2 1 2 1\n1 "
          "1 2 3\n"
          "$EndElements\n",
      0, "no hexahedra", true);
  // truncated binary
  std::string b = swapped_msh22();
  bad(b.substr(0, b.find("$EndNodes") - 20), 5, "ends inside binary data");
}

}  // namespace

// Named volume blocks (HexMesh::block, block_names) in every hex writer and the readers that carry
// them (docs/FORMATS.md, "Blocks"). Gmsh's and meshio's view of the same files is checked by
// io.readback.* (tests/io/readback_*.py, the blocks* samples).
#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <rigidsweep/io/mesh_io.hpp>
#include <sstream>

#include "io_test_util.hpp"

namespace {

using namespace rstest;

struct MshVariant {
  int version;
  bool binary;
  std::string label() const { return std::to_string(version) + (binary ? "b" : "a"); }
};

MeshWriteOptions options(const MshVariant& v) {
  MeshWriteOptions o;
  o.msh_version = v.version;
  o.binary = v.binary;
  return o;
}

/// Hexes per block id.
std::map<Index, std::size_t> block_sizes(const HexMesh& m) {
  std::map<Index, std::size_t> n;
  for (Index b : m.block) ++n[b];
  return n;
}

/// The `$PhysicalNames` lines of an MSH file ("dim tag \"name\"").
std::vector<std::string> physical_names(const std::string& text) {
  std::vector<std::string> out;
  const std::size_t b = text.find("$PhysicalNames\n");
  const std::size_t e = text.find("$EndPhysicalNames");
  if (b == std::string::npos || e == std::string::npos) return out;
  std::istringstream in(text.substr(b, e - b));
  std::string line;
  std::getline(in, line);  // $PhysicalNames
  std::getline(in, line);  // count
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

class MshBlocks : public ::testing::TestWithParam<MshVariant> {};

TEST_P(MshBlocks, NamedBlocksReadBackWithTheirNamesHexOrderAndSurfaces) {
  const MshVariant v = GetParam();
  const fs::path d = temp_dir("blocks_msh_" + v.label());
  HexMesh m = two_block_box(4, 3, 2);
  ASSERT_EQ(block_sizes(m), (std::map<Index, std::size_t>{{0, 12}, {1, 12}}));
  const fs::path p = d / "m.msh";
  write_hex_mesh(p, m, options(v));
  const std::vector<std::string> names = physical_names(read_file(p));
  // 4 face groups (source, target, side, rod_tube) are physical surfaces 1..4, the blocks volumes 5, 6.
  EXPECT_EQ(names, (std::vector<std::string>{"2 1 \"source\"", "2 2 \"target\"", "2 3 \"side\"",
                                             "2 4 \"rod_tube\"", "3 5 \"rod\"", "3 6 \"tube\""}));
  const HexMesh back = read_hex_mesh(p);
  EXPECT_EQ(back.block_names, m.block_names);
  EXPECT_EQ(back.volume_name, "volume") << "a mesh of named blocks has no volume group of its own";
  if (v.version == 22) {  // no element data in 2.2 (docs/FORMATS.md); the blocks are the volumes
    m.layer.clear();
    m.cell_fields.clear();
  }
  expect_hex_equal(m, back, false);
  ASSERT_EQ(back.surfaces.size(), 4u);
  EXPECT_EQ(back.surfaces[3].name, "rod_tube");
  EXPECT_EQ(back.surfaces[3].hex, m.surfaces[3].hex) << "interface quads keep the hex they were given by";
}

TEST_P(MshBlocks, UnnamedBlocksAreBlockNAndReadBackUnnamed) {
  const MshVariant v = GetParam();
  const fs::path d = temp_dir("blocks_msh_unnamed_" + v.label());
  HexMesh m = hex_box(4, 2, 2);  // blocks 0 and 1, no names
  m.volume_name = "solid";
  const fs::path p = d / "m.msh";
  write_hex_mesh(p, m, options(v));
  const std::vector<std::string> names = physical_names(read_file(p));
  ASSERT_EQ(names.size(), 5u);
  EXPECT_EQ(names[3], "3 4 \"block_0\"");
  EXPECT_EQ(names[4], "3 5 \"block_1\"");
  const HexMesh back = read_hex_mesh(p);
  EXPECT_TRUE(back.block_names.empty()) << "block_<b> throughout means unnamed";
  EXPECT_EQ(back.block, m.block);
  EXPECT_EQ(back.volume_name, "volume") << "volume_name is not written for several blocks";
}

TEST_P(MshBlocks, OneUnnamedBlockIsTheOneVolumeOfOld) {
  const MshVariant v = GetParam();
  const fs::path d = temp_dir("blocks_msh_one_" + v.label());
  HexMesh m = hex_box(2, 2, 2);
  m.block.clear();
  m.volume_name = "solid";
  write_hex_mesh(d / "none.msh", m, options(v));
  m.block.assign(m.hexes.size(), 0);  // one block given explicitly: the same file but the `block` data
  write_hex_mesh(d / "zero.msh", m, options(v));
  for (const char* f : {"none.msh", "zero.msh"}) {
    const std::string text = read_file(d / f);
    EXPECT_EQ(physical_names(text).back(), "3 4 \"solid\"") << f;
    if (!v.binary && v.version == 41) {
      EXPECT_NE(text.find("$Entities\n0 0 3 1\n"), std::string::npos) << f;
      EXPECT_NE(text.find("\n3 1 5 8\n"), std::string::npos) << f << ": one hex block on volume 1";
    }
    const HexMesh back = read_hex_mesh(d / f);
    EXPECT_EQ(back.volume_name, "solid") << f;
    EXPECT_TRUE(back.block_names.empty()) << f;
  }
  // One named block: its name is the volume's.
  HexMesh n = hex_box(2, 1, 1);
  n.block.clear();
  n.block_names = {"rod"};
  write_hex_mesh(d / "named.msh", n, options(v));
  EXPECT_EQ(physical_names(read_file(d / "named.msh")).back(), "3 4 \"rod\"");
  EXPECT_EQ(read_hex_mesh(d / "named.msh").volume_name, "rod");
}

INSTANTIATE_TEST_SUITE_P(Versions, MshBlocks,
                         ::testing::Values(MshVariant{41, false}, MshVariant{41, true}, MshVariant{22, false},
                                           MshVariant{22, true}),
                         [](const auto& test) { return "v" + test.param.label(); });

TEST(MshBlocks, SortedBlocksGiveOneElementBlockPerBlock) {
  const fs::path d = temp_dir("blocks_msh_sorted");
  HexMesh m = two_block_box(4, 1, 1);  // hex order: rod rod tube tube
  ASSERT_EQ(m.block, (std::vector<Index>{0, 0, 1, 1}));
  write_hex_mesh(d / "m.msh", m);
  const std::string text = read_file(d / "m.msh");
  EXPECT_NE(text.find("\n3 1 5 2\n1 "), std::string::npos) << "rod: hexes 1, 2 on volume 1";
  EXPECT_NE(text.find("\n3 2 5 2\n3 "), std::string::npos) << "tube: hexes 3, 4 on volume 2";
  // Interleaved blocks: one element block per run, tags still in hex order.
  HexMesh w = two_block_box(4, 2, 1);
  w.block = {0, 1, 0, 1, 1, 0, 1, 0};
  write_hex_mesh(d / "w.msh", w);
  const HexMesh back = read_hex_mesh(d / "w.msh");
  EXPECT_EQ(back.block, w.block);
  EXPECT_EQ(back.hexes, w.hexes);
  EXPECT_EQ(back.block_names, w.block_names);
}

TEST(VtuBlocks, NamesRideInFieldDataAndReadBack) {
  const fs::path d = temp_dir("blocks_vtu");
  const HexMesh m = two_block_box(4, 3, 2);
  write_hex_mesh(d / "m.vtu", m);
  const std::string text = read_file(d / "m.vtu");
  EXPECT_NE(text.find("<FieldData>"), std::string::npos);
  EXPECT_NE(text.find(" 114 111 100 0\n"), std::string::npos) << "'rod' and its 0 byte";
  const HexMesh back = read_hex_mesh(d / "m.vtu");
  EXPECT_EQ(back.block, m.block);
  EXPECT_EQ(back.block_names, m.block_names);
  EXPECT_EQ(back.hexes, m.hexes);
  // Legacy VTK keeps the block ids (cell data) but not the names (docs/FORMATS.md).
  write_hex_mesh(d / "m.vtk", m);
  const HexMesh legacy = read_hex_mesh(d / "m.vtk");
  EXPECT_EQ(legacy.block, m.block);
  EXPECT_TRUE(legacy.block_names.empty());
  // Names that do not fit the blocks are a ParseError, not a mesh the writers reject.
  std::string bad = text;
  bad.replace(bad.find(" 116 117 98 101 0"), 17, " 114 111 100 0");  // "tube" -> "rod"
  write_file(d / "bad.vtu", bad);
  expect_parse_error([&] { (void)read_hex_mesh(d / "bad.vtu"); }, 5, "repeated name 'rod'");
}

/// ELSET name -> element labels of an Abaqus file.
std::map<std::string, std::vector<int>> elsets(const std::string& text) {
  std::map<std::string, std::vector<int>> out;
  std::istringstream in(text);
  std::string line;
  std::vector<int>* cur = nullptr;
  while (std::getline(in, line)) {
    if (line.rfind("*", 0) == 0) {
      cur = nullptr;
      const std::size_t p = line.find("ELSET=");
      if (line.rfind("*ELSET", 0) == 0 && p != std::string::npos) cur = &out[line.substr(p + 6)];
      continue;
    }
    if (!cur) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    for (int v; ls >> v;) cur->push_back(v);
  }
  return out;
}

TEST(InpBlocks, OneElsetPerBlockNamedByBlockNames) {
  const fs::path d = temp_dir("blocks_inp");
  const HexMesh m = two_block_box(4, 3, 2);
  write_hex_mesh(d / "m.inp", m);
  const auto sets = elsets(read_file(d / "m.inp"));
  std::vector<int> rod, tube;
  for (std::size_t e = 0; e < m.block.size(); ++e)
    (m.block[e] == 0 ? rod : tube).push_back(static_cast<int>(e) + 1);
  EXPECT_EQ(sets.at("rod"), rod);
  EXPECT_EQ(sets.at("tube"), tube);
  EXPECT_EQ(sets.count("block_0"), 0u);
  EXPECT_NE(read_file(d / "m.inp").find("*ELEMENT, TYPE=C3D8, ELSET=volume\n"), std::string::npos)
      << "the all-hex set stays";
  HexMesh u = m;
  u.block_names.clear();
  write_hex_mesh(d / "u.inp", u);
  const auto usets = elsets(read_file(d / "u.inp"));
  EXPECT_EQ(usets.at("block_0"), rod);
  EXPECT_EQ(usets.at("block_1"), tube);
}

TEST(HexWriters, RejectBadBlockNamesWithoutWriting) {
  const fs::path d = temp_dir("blocks_bad");
  auto expect_bad = [&](const HexMesh& m, const std::string& needle) {
    for (const char* ext : {".msh", ".vtu", ".vtk", ".inp", ".exo"}) {
      try {
        write_hex_mesh(d / (std::string("m") + ext), m);
        ADD_FAILURE() << ext << ": expected InvalidMeshError about " << needle;
      } catch (const InvalidMeshError& e) {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << ext << ": " << e.what();
      } catch (const InvalidInputError& e) {
        // a build without Exodus says so before looking at the mesh
        EXPECT_EQ(std::string(ext), ".exo") << e.what();
      }
    }
  };
  HexMesh m = two_block_box(4, 1, 1);
  m.block_names = {"rod"};
  expect_bad(m, "block_names has 1 names but the block ids go up to 1");
  m.block_names = {"rod", ""};
  expect_bad(m, "block_names[1] is empty");
  m.block_names = {"rod", "rod"};
  expect_bad(m, "blocks 0 and 1 are both named 'rod'");
  HexMesh one = hex_box(1, 1, 1);
  one.block.clear();
  one.block_names = {""};
  expect_bad(one, "block_names[0] is empty");
  EXPECT_TRUE(fs::is_empty(d));
  // More names than blocks is fine (a block without hexes).
  m.block_names = {"rod", "tube", "spare"};
  EXPECT_NO_THROW(write_hex_mesh(d / "spare.msh", m));
}

}  // namespace

// Files written by Gmsh's and meshio's own writers (tests/io/make_foreign.py), read by rigidsweep.
// Run through the ctest entry io.foreign.read, which sets RIGIDSWEEP_FOREIGN_DIR after the fixture
// io.foreign.make wrote them; skipped when run without it.
#include <cstdlib>
#include <map>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <sstream>

#include "io_test_util.hpp"

namespace {

using namespace rstest;

TEST(ForeignFiles, EveryFileReadsWithTheCountsItsWriterReports) {
  const char* dir = std::getenv("RIGIDSWEEP_FOREIGN_DIR");
  if (dir == nullptr || !fs::exists(fs::path(dir) / "expected.txt"))
    GTEST_SKIP() << "run through ctest (io.foreign.read)";
  std::istringstream list(read_file(fs::path(dir) / "expected.txt"));
  std::string line;
  int files = 0;
  while (std::getline(list, line)) {
    if (line.empty()) continue;
    std::istringstream ls(line);
    std::string name, kind;
    std::size_t nodes = 0, cells = 0;
    ls >> name >> kind >> nodes >> cells;
    std::map<std::string, std::size_t> groups;
    for (std::string g; ls >> g;) groups[g.substr(0, g.find('='))] = std::stoul(g.substr(g.find('=') + 1));
    const fs::path p = fs::path(dir) / name;
    SCOPED_TRACE(name);
    ++files;
    try {
      if (kind == "poly") {
        PolyMesh2 m = read_poly_mesh(p);
        EXPECT_EQ(m.points.size(), nodes);
        EXPECT_EQ(m.faces.size(), cells);
        const ValidationReport r = validate_mesh(m);
        EXPECT_EQ(r.n_components, 1);
      } else {
        const HexMesh m = read_hex_mesh(p);
        EXPECT_EQ(m.nodes.size(), nodes);
        EXPECT_EQ(m.hexes.size(), cells);
        // "@name=hexes": a block of that name (Gmsh multi-volume files, one physical volume each).
        std::map<std::string, std::size_t> blocks;
        for (auto it = groups.begin(); it != groups.end();) {
          if (it->first.rfind('@', 0) == 0) {
            blocks[it->first.substr(1)] = it->second;
            it = groups.erase(it);
          } else {
            ++it;
          }
        }
        if (!blocks.empty()) {
          std::map<std::string, std::size_t> got_blocks;
          ASSERT_EQ(m.block_names.size(), blocks.size());
          for (Index b : m.block) ++got_blocks[m.block_names.at(static_cast<std::size_t>(b))];
          EXPECT_EQ(got_blocks, blocks);
          EXPECT_EQ(m.volume_name, "volume") << "named blocks leave the mesh unnamed";
        }
        std::map<std::string, std::size_t> got;
        for (const FaceGroup& g : m.surfaces) {
          got[g.name] = g.quads.size();
          for (std::size_t q = 0; q < g.quads.size(); ++q) {
            ASSERT_GE(g.hex[q], 0);
            ASSERT_GE(g.local_face[q], 0);
          }
        }
        EXPECT_EQ(got, groups);
        if (!groups.empty() && blocks.empty()) {
          EXPECT_EQ(m.volume_name, "solid");
        }
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(files, 10);
}

}  // namespace

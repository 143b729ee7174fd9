// Second-order hexes (hex20, hex27) through the readers that read them: .msh, .vtu in every
// encoding and legacy .vtk give back the same nodes in the same Gmsh slots, corners first, with the
// face groups' quad8/quad9 (docs/FORMATS.md "Second-order hexes"). The node orders against other
// programs' readers are checked in sweep.second_order.* (Gmsh, meshio, VTK).
#include <algorithm>
#include <map>
#include <regex>
#include <rigidsweep/io/mesh_io.hpp>
#include <set>
#include <sstream>

#include "io_test_util.hpp"

namespace {

using namespace rstest;

std::size_t at(Index i) {
  return static_cast<std::size_t>(i);
}

/// hex_box raised to hex20 / hex27: shared mid nodes, each pushed off the straight place by its own
/// small amount, so that a node in a wrong slot is a different point.
HexMesh second_order_box(int npe) {
  HexMesh m = hex_box(3, 2, 2);
  m.nodes_per_hex = npe;
  std::map<std::vector<Index>, Index> made;
  auto node = [&](std::vector<Index> key, const Vec3& x) {
    std::sort(key.begin(), key.end());
    auto [it, fresh] = made.try_emplace(key, m.n_nodes());
    if (fresh) {
      const double k = static_cast<double>(made.size());
      m.nodes.push_back(x + Vec3(0.003 * std::sin(k), 0.002 * std::cos(3 * k), 0.001 * std::sin(5 * k)));
    }
    return it->second;
  };
  for (const Hex& h : m.hexes) {
    Hex27 h2{};
    for (std::size_t k = 0; k < 8; ++k) h2[k] = h[k];
    for (std::size_t e = 0; e < 12; ++e) {
      const Index a = h[at(hex27_edges[e][0])], b = h[at(hex27_edges[e][1])];
      h2[8 + e] = node({a, b}, 0.5 * (m.nodes[at(a)] + m.nodes[at(b)]));
    }
    if (npe == 27) {
      for (std::size_t f = 0; f < 6; ++f) {
        std::vector<Index> key;
        Vec3 c = Vec3::Zero();
        for (int v : hex27_faces[f]) {
          key.push_back(h[at(v)]);
          c += 0.25 * m.nodes[at(h[at(v)])];
        }
        h2[20 + f] = node(key, c);
      }
      Vec3 c = Vec3::Zero();
      for (Index v : h) c += 0.125 * m.nodes[at(v)];
      h2[26] = node({h.begin(), h.end()}, c);
    }
    m.hexes2.push_back(h2);
  }
  return m;
}

void expect_same_second_order(const HexMesh& a, const HexMesh& b) {
  ASSERT_EQ(b.nodes_per_hex, a.nodes_per_hex);
  ASSERT_EQ(b.hexes2.size(), a.hexes2.size());
  ASSERT_EQ(b.nodes.size(), a.nodes.size());
  for (std::size_t e = 0; e < a.hexes2.size(); ++e) {
    for (std::size_t k = 0; k < static_cast<std::size_t>(a.nodes_per_hex); ++k) {
      EXPECT_EQ(b.nodes[at(b.hexes2[e][k])], a.nodes[at(a.hexes2[e][k])]) << "hex " << e << " slot " << k;
      if (k < 8) {
        EXPECT_EQ(b.hexes2[e][k], b.hexes[e][k]);
      }
    }
  }
  // HexMesh's rule: every corner node before every other node.
  Index max_corner = -1;
  for (const Hex& h : b.hexes)
    for (Index v : h) max_corner = std::max(max_corner, v);
  std::set<Index> corners;
  for (const Hex& h : b.hexes) corners.insert(h.begin(), h.end());
  EXPECT_EQ(static_cast<std::size_t>(max_corner) + 1, corners.size()) << "corners come first";
  // The face groups: the same faces, each with its hex's mid nodes.
  ASSERT_EQ(b.surfaces.size(), a.surfaces.size());
  for (std::size_t g = 0; g < a.surfaces.size(); ++g) {
    ASSERT_EQ(b.surfaces[g].quads.size(), a.surfaces[g].quads.size()) << a.surfaces[g].name;
    for (std::size_t q = 0; q < a.surfaces[g].quads.size(); ++q) {
      const auto fa = group_quad9(a, a.surfaces[g], q);
      const auto fb = group_quad9(b, b.surfaces[g], q);
      ASSERT_TRUE(fa && fb);
      const std::size_t n = a.nodes_per_hex == 27 ? 9 : 8;
      for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(b.nodes[at((*fb)[k])], a.nodes[at((*fa)[k])]);
    }
  }
  EXPECT_EQ(b.layer, a.layer);
  EXPECT_EQ(b.block, a.block);
}

TEST(SecondOrderIo, EveryReaderGivesBackTheSameSlots) {
  const fs::path d = temp_dir("second_order_io");
  for (int npe : {20, 27}) {
    const HexMesh m = second_order_box(npe);
    std::vector<std::pair<std::string, MeshWriteOptions>> files;
    for (VtuEncoding e : {VtuEncoding::ascii, VtuEncoding::binary, VtuEncoding::appended})
      for (bool z : {false, true}) {
        if (e == VtuEncoding::ascii && z) continue;
        MeshWriteOptions o;
        o.vtu_encoding = e;
        o.compress = z;
        files.emplace_back(fmt::format("m{}_{}{}.vtu", npe, static_cast<int>(e), z ? "z" : ""), o);
      }
    files.emplace_back(fmt::format("m{}.vtk", npe), MeshWriteOptions{});
    files.emplace_back(fmt::format("m{}.msh", npe), MeshWriteOptions{});
    for (const auto& [name, o] : files) {
      SCOPED_TRACE(name);
      write_hex_mesh(d / name, m, o);
      const HexMesh back = read_hex_mesh(d / name);
      if (name.ends_with(".vtk")) {
        // Legacy VTK carries no face groups.
        HexMesh bare = m;
        bare.surfaces.clear();
        expect_same_second_order(bare, back);
      } else {
        expect_same_second_order(m, back);
      }
    }
  }
}

TEST(SecondOrderIo, AGroupQuadWhoseMidNodesAreNotItsFacesIsNamed) {
  const fs::path d = temp_dir("second_order_io_bad");
  write_hex_mesh(d / "m.vtu", second_order_box(27));
  std::string text = read_file(d / "m.vtu");
  // The last cell is a quad9 of a face group: swap two of its mid-edge nodes.
  const std::regex conn(R"(Name="connectivity"[^>]*>([^<]*)<)");
  std::smatch s;
  ASSERT_TRUE(std::regex_search(text, s, conn));
  std::vector<std::string> v;
  std::istringstream in(s[1].str());
  for (std::string t; in >> t;) v.push_back(t);
  ASSERT_GE(v.size(), 9u);
  std::swap(v[v.size() - 5], v[v.size() - 4]);
  std::string joined;
  for (const std::string& t : v) joined += t + " ";
  text.replace(static_cast<std::size_t>(s.position(1)), static_cast<std::size_t>(s.length(1)), joined);
  write_file(d / "bad.vtu", text);
  try {
    (void)read_hex_mesh(d / "bad.vtu");
    FAIL() << "read a quad9 whose mid nodes are another face's";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("its hexahedron's face has point"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.vtu:"), std::string::npos) << e.what();
  }
}

}  // namespace

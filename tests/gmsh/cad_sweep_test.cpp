// The CAD sweep end to end (issue 14, "What must hold"): every example of examples/cad swept by
// sweep_cad with default options, and its mesh checked independently of the library's own checks:
// hexes by their 8 corner tetrahedra, boundary nodes on their CAD faces through Gmsh's own
// getClosestPoint (the same file imported and fragmented here), hex counts, the source/target pair
// examples/cad/README.md names, the same mesh when that pair is named by hand, and conformity of the
// assemblies (no duplicate nodes, each shared face's quads between one hex of each volume).
#include <gtest/gtest.h>

#ifdef RIGIDSWEEP_HAVE_GMSH
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>
#ifdef RIGIDSWEEP_TEST_GMSH_API
#include <gmsh.h>
#endif
#endif

namespace rigidsweep {
namespace {

#ifndef RIGIDSWEEP_HAVE_GMSH

TEST(CadSweep, NeedsTheGmshModule) {
  GTEST_SKIP() << "built without the Gmsh module (RIGIDSWEEP_WITH_GMSH)";
}

#else

namespace fs = std::filesystem;

/// A pins file (not committed) is made once per build folder by examples/cad/make_cad_examples.py
/// (Debian's python3-gmsh), written in a folder of its own and renamed, so that test processes
/// running side by side never read a half-written file.
std::string pins_file(int pins) {
  const fs::path dir = fs::path(RIGIDSWEEP_BINARY_DIR) / "tests" / "gmsh_pins";
  const fs::path file = dir / ("pins_block_" + std::to_string(pins) + ".step");
  if (fs::exists(file)) return file.string();
  const fs::path tmp =
      dir / ("tmp_" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  fs::create_directories(tmp);
  const std::string cmd = std::string(RIGIDSWEEP_PYTHON) + " " + RIGIDSWEEP_SOURCE_DIR +
                          "/examples/cad/make_cad_examples.py " + tmp.string() + " --pins " +
                          std::to_string(pins) + " > " + (tmp / "log.txt").string() + " 2>&1";
  if (std::system(cmd.c_str()) != 0 || !fs::exists(tmp / file.filename()))
    throw std::runtime_error("could not make " + file.string() + " with: " + cmd);
  fs::rename(tmp / file.filename(), file);
  fs::remove_all(tmp);
  return file.string();
}

std::string cad_file(const std::string& stem) {
  if (stem.rfind("pins_block_", 0) == 0) return pins_file(std::stoi(stem.substr(11)));
  return (fs::path(RIGIDSWEEP_SOURCE_DIR) / "examples" / "cad" / (stem + ".step")).string();
}

/// An example and the source/target pair (unordered) of each volume, by volume name, as
/// examples/cad/README.md names them. A pins block (N pins through a block of height 2, made by
/// make_cad_examples.py --pins N) is renumbered by the fragment: there the caps a person would
/// choose are the faces at z = 0 and z = 2, and each pin's side is shared with the block.
struct Example {
  std::string stem;
  std::map<std::string, std::set<int> > pairs;
  std::set<int> shared_faces;  ///< faces between two volumes (after the fragment)
  int pins = 0;
};

std::ostream& operator<<(std::ostream& os, const Example& e) {
  return os << e.stem;
}

const std::vector<Example>& examples() {
  static const std::vector<Example> all{
      {"cylinder", {{"cylinder", {3, 2}}}, {}},
      {"loft_circle_square", {{"loft", {5, 6}}}, {}},
      {"revolve", {{"revolved", {5, 6}}}, {}},
      {"bent_pipe", {{"pipe", {2, 3}}}, {}},
      {"domed_cylinder", {{"domed", {3, 2}}}, {}},
      {"plate_hole_loft", {{"plate", {2, 4}}}, {}},
      {"rod_in_tube", {{"rod", {3, 2}}, {"tube", {6, 5}}}, {1}},
      {"stacked", {{"cylinder", {3, 2}}, {"loft", {2, 8}}, {"block", {8, 13}}}, {2, 8}},
      {"twisted_loft", {{"twisted", {5, 6}}}, {}},
      {"l_shape", {{"foot", {3, 4}}, {"leg", {10, 11}}}, {6}},
      {"pipe_line_arc_line", {{"elbow", {1, 5}}}, {}},  // three bands of side faces
      {"pins_block_4", {}, {}, 4},  // 2 x 2 pins: once stopped on a false crossing of its straight side
      {"pins_block_6", {}, {}, 6},
  };
  return all;
}

struct Swept {
  CadSweepResult result;
  double seconds = 0.0;
};

/// One sweep per example and process (the tests of one example share it).
const Swept& swept(const std::string& stem) {
  static std::map<std::string, Swept> cache;
  auto it = cache.find(stem);
  if (it != cache.end()) return it->second;
  CadSweepSpec spec;
  spec.file = cad_file(stem);
  const auto t0 = std::chrono::steady_clock::now();
  Swept s;
  s.result = sweep_cad(spec);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << stem << ": swept in " << s.seconds << " s, " << s.result.mesh.n_hexes() << " hexes, "
            << s.result.mesh.n_nodes() << " nodes\n";
  return cache.emplace(stem, std::move(s)).first->second;
}

Index block_of(const HexMesh& m, std::size_t h) {
  return m.block.empty() ? 0 : m.block[h];
}

/// Index of a volume (by tag) in the classification, which is the block id of its hexes.
std::size_t volume_index(const CadClassification& cls, int tag) {
  for (std::size_t i = 0; i < cls.volumes.size(); ++i)
    if (cls.volumes[i].volume == tag) return i;
  ADD_FAILURE() << "no volume " << tag << " in the classification";
  return 0;
}

double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3 u = b - a, v = c - a, w = d - a;
  return (u.x() * (v.y() * w.z() - v.z() * w.y()) - u.y() * (v.x() * w.z() - v.z() * w.x()) +
          u.z() * (v.x() * w.y() - v.y() * w.x())) /
         6.0;
}

/// The 8 corner tetrahedra of a hex (corner, then its three neighbours in right-handed order).
constexpr std::array<std::array<int, 4>, 8> corner_tets{{{0, 1, 3, 4},
                                                         {1, 2, 0, 5},
                                                         {2, 3, 1, 6},
                                                         {3, 0, 2, 7},
                                                         {4, 7, 5, 0},
                                                         {5, 4, 6, 1},
                                                         {6, 5, 7, 2},
                                                         {7, 6, 4, 3}}};

using FaceKey = std::array<Index, 4>;

FaceKey key_of(std::array<Index, 4> q) {
  std::sort(q.begin(), q.end());
  return q;
}

/// Every hex face (sorted node ids) and the hexes that have it.
std::map<FaceKey, std::vector<Index> > hex_faces(const HexMesh& m) {
  std::map<FaceKey, std::vector<Index> > out;
  for (std::size_t h = 0; h < m.hexes.size(); ++h)
    for (const auto& lf : hex_local_faces) {
      std::array<Index, 4> q{};
      for (int k = 0; k < 4; ++k)
        q[static_cast<std::size_t>(k)] = m.hexes[h][static_cast<std::size_t>(lf[k])];
      out[key_of(q)].push_back(static_cast<Index>(h));
    }
  return out;
}

/// Faces that two volumes of the model hold.
std::set<int> shared_faces_of(const CadTopology& topo) {
  std::map<int, int> holders;
  for (const CadVolume& v : topo.volumes)
    for (int f : v.faces) ++holders[f];
  std::set<int> shared;
  for (const auto& [f, n] : holders)
    if (n > 1) shared.insert(f);
  return shared;
}

class CadExample : public ::testing::TestWithParam<Example> {};

TEST(CadSweepCheck, CornerTetrahedraCatchAnInvertedHex) {
  // The check below on a unit cube, and on the cube with one corner pushed through the opposite
  // face: the independent check must see it.
  std::vector<Vec3> x{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const auto min_corner = [&] {
    double v = 1e300;
    for (const auto& t : corner_tets)
      v = std::min(v, tet_volume(x[static_cast<std::size_t>(t[0])], x[static_cast<std::size_t>(t[1])],
                                 x[static_cast<std::size_t>(t[2])], x[static_cast<std::size_t>(t[3])]));
    return v;
  };
  EXPECT_NEAR(min_corner(), 1.0 / 6.0, 1e-15);
  x[6] = Vec3(0.2, 0.2, 0.2);
  EXPECT_LT(min_corner(), 0.0);
}

TEST_P(CadExample, NoInvertedHexAndHexCountsAreSourceQuadsTimesLayers) {
  const Example& ex = GetParam();
  const CadSweepResult& r = swept(ex.stem).result;
  const HexMesh& m = r.mesh;
  ASSERT_GT(m.n_hexes(), 0);
  // Independent validity: every corner tetrahedron of every hex has a positive volume.
  const double size = r.classification.topology.model_size;
  ASSERT_GT(size, 0.0);
  Index inverted = 0;
  double worst = 1e300;
  for (const Hex& h : m.hexes) {
    double v = 1e300;
    for (const auto& t : corner_tets)
      v = std::min(v, tet_volume(m.nodes[static_cast<std::size_t>(h[static_cast<std::size_t>(t[0])])],
                                 m.nodes[static_cast<std::size_t>(h[static_cast<std::size_t>(t[1])])],
                                 m.nodes[static_cast<std::size_t>(h[static_cast<std::size_t>(t[2])])],
                                 m.nodes[static_cast<std::size_t>(h[static_cast<std::size_t>(t[3])])]));
    if (!(v > 0.0)) ++inverted;
    worst = std::min(worst, v);
  }
  EXPECT_EQ(inverted, 0) << ex.stem << ": smallest corner tetrahedron " << worst;
  for (const Vec3& p : m.nodes) ASSERT_TRUE(p.allFinite());

  // Per volume: hexes = source quads x layers, and that many hexes carry its block id.
  const CadClassification& cls = r.classification;
  ASSERT_EQ(r.volumes.size(), cls.volumes.size());
  ASSERT_EQ(cls.layers.size(), cls.volumes.size());
  std::vector<Index> per_block(cls.volumes.size(), 0), max_layer(cls.volumes.size(), -1);
  ASSERT_EQ(m.layer.size(), m.hexes.size());
  for (std::size_t h = 0; h < m.hexes.size(); ++h) {
    const Index b = block_of(m, h);
    ASSERT_GE(b, 0);
    ASSERT_LT(static_cast<std::size_t>(b), per_block.size());
    ++per_block[static_cast<std::size_t>(b)];
    max_layer[static_cast<std::size_t>(b)] = std::max(max_layer[static_cast<std::size_t>(b)], m.layer[h]);
  }
  Index total = 0;
  for (const CadVolumeReport& v : r.volumes) {
    const std::size_t i = volume_index(cls, v.classification.volume);
    EXPECT_GT(v.source_quads, 0);
    EXPECT_GT(v.layers, 0);
    EXPECT_EQ(v.layers, cls.layers[i]) << v.classification.name;
    EXPECT_EQ(v.hexes, v.source_quads * v.layers) << v.classification.name;
    EXPECT_EQ(per_block[i], v.hexes) << v.classification.name;
    EXPECT_EQ(max_layer[i], v.layers - 1) << v.classification.name;
    total += v.hexes;
    // The per-volume cap groups have one quad per source quad.
    for (const std::string& g : {v.classification.name + "_source", v.classification.name + "_target"}) {
      auto it =
          std::find_if(m.surfaces.begin(), m.surfaces.end(), [&](const FaceGroup& f) { return f.name == g; });
      ASSERT_NE(it, m.surfaces.end()) << "no group " << g;
      EXPECT_EQ(static_cast<Index>(it->quads.size()), v.source_quads) << g;
    }
  }
  EXPECT_EQ(total, m.n_hexes());
  if (cls.volumes.size() > 1) {
    ASSERT_EQ(m.block_names.size(), cls.volumes.size());
    for (std::size_t i = 0; i < cls.volumes.size(); ++i) EXPECT_EQ(m.block_names[i], cls.volumes[i].name);
  }
}

TEST_P(CadExample, ClassificationPicksThePairAPersonWould) {
  const Example& ex = GetParam();
  const CadSweepResult& r = swept(ex.stem).result;
  const CadClassification& cls = r.classification;
  if (ex.pins > 0) {
    // The block and each pin sweep from z = 0 to z = 2 (either way): their cap groups lie there.
    ASSERT_EQ(cls.volumes.size(), static_cast<std::size_t>(ex.pins) + 1);
    for (const CadVolumeClass& c : cls.volumes) {
      EXPECT_TRUE(c.name == "block" || c.name.rfind("pin_", 0) == 0) << c.name;
      EXPECT_TRUE(c.sweepable) << c.reason;
      std::set<double> z;
      for (const std::string& g : {c.name + "_source", c.name + "_target"}) {
        auto it = std::find_if(r.mesh.surfaces.begin(), r.mesh.surfaces.end(),
                               [&](const FaceGroup& f) { return f.name == g; });
        ASSERT_NE(it, r.mesh.surfaces.end()) << g;
        double lo = 1e300, hi = -1e300;
        for (const Quad& q : it->quads)
          for (Index v : q) {
            lo = std::min(lo, r.mesh.nodes[static_cast<std::size_t>(v)].z());
            hi = std::max(hi, r.mesh.nodes[static_cast<std::size_t>(v)].z());
          }
        EXPECT_NEAR(lo, hi, 1e-12) << g << " is not a horizontal face";
        z.insert(std::round(lo * 1e6) / 1e6);
      }
      EXPECT_EQ(z, (std::set<double>{0.0, 2.0})) << c.name;
    }
    return;
  }
  ASSERT_EQ(cls.volumes.size(), ex.pairs.size());
  for (const CadVolumeClass& c : cls.volumes) {
    ASSERT_TRUE(ex.pairs.count(c.name)) << ex.stem << ": unexpected volume name '" << c.name << "'";
    EXPECT_TRUE(c.sweepable) << c.reason;
    EXPECT_FALSE(c.chosen_by_user);
    EXPECT_EQ((std::set<int>{c.source, c.target}), ex.pairs.at(c.name))
        << ex.stem << " volume '" << c.name << "': source " << c.source << ", target " << c.target;
  }
  // A shared cap is never the target of both its volumes.
  std::set<int> targets;
  for (const CadVolumeClass& c : cls.volumes) EXPECT_TRUE(targets.insert(c.target).second) << c.target;
}

TEST_P(CadExample, GroupsCoverEveryCadFaceOnceAndTheMeshIsConformal) {
  const Example& ex = GetParam();
  const CadSweepResult& r = swept(ex.stem).result;
  const HexMesh& m = r.mesh;
  const CadTopology& topo = r.classification.topology;
  ASSERT_EQ(r.surface_face.size(), m.surfaces.size());
  // One group per CAD face, named by it; three per volume besides.
  std::map<int, std::size_t> group_of;
  std::size_t per_volume = 0;
  for (std::size_t g = 0; g < m.surfaces.size(); ++g) {
    const int f = r.surface_face[g];
    if (f == 0) {
      ++per_volume;
      continue;
    }
    EXPECT_TRUE(group_of.emplace(f, g).second) << "face " << f << " has two groups";
    ASSERT_TRUE(topo.faces.count(f)) << "group " << m.surfaces[g].name << " on unknown face " << f;
    EXPECT_EQ(m.surfaces[g].name, topo.faces.at(f).name);
    EXPECT_EQ(m.surfaces[g].name, "surface_" + std::to_string(f));
    EXPECT_FALSE(m.surfaces[g].quads.empty()) << m.surfaces[g].name;
  }
  EXPECT_EQ(per_volume, 3 * topo.volumes.size());
  std::set<int> faces;
  std::map<int, int> holders;
  for (const CadVolume& v : topo.volumes)
    for (int f : v.faces) {
      faces.insert(f);
      ++holders[f];
    }
  std::set<int> grouped;
  for (const auto& [f, g] : group_of) grouped.insert(f);
  EXPECT_EQ(grouped, faces);
  const std::set<int> shared = shared_faces_of(topo);
  if (ex.pins > 0) {
    EXPECT_EQ(shared.size(), static_cast<std::size_t>(ex.pins)) << "each pin's side, shared with the block";
  } else {
    EXPECT_EQ(shared, ex.shared_faces);
  }

  // Conformal: every hex face belongs to one or two hexes; the faces of one hex are exactly the
  // quads of the CAD faces on the boundary (not the shared ones), each once.
  const std::map<FaceKey, std::vector<Index> > hf = hex_faces(m);
  std::multiset<FaceKey> boundary, grouped_quads;
  for (const auto& [k, hs] : hf) {
    ASSERT_LE(hs.size(), 2u);
    if (hs.size() == 1) boundary.insert(k);
  }
  for (const auto& [f, g] : group_of) {
    if (shared.count(f)) continue;
    const FaceGroup& grp = m.surfaces[g];
    ASSERT_EQ(grp.hex.size(), grp.quads.size());
    for (std::size_t q = 0; q < grp.quads.size(); ++q) {
      grouped_quads.insert(key_of(grp.quads[q]));
      // The quad is the stated local face of the stated hex.
      const Hex& h = m.hexes[static_cast<std::size_t>(grp.hex[q])];
      std::array<Index, 4> lf{};
      for (int k = 0; k < 4; ++k)
        lf[static_cast<std::size_t>(k)] = h[static_cast<std::size_t>(
            hex_local_faces[static_cast<std::size_t>(grp.local_face[q])][static_cast<std::size_t>(k)])];
      EXPECT_EQ(lf, grp.quads[q]) << grp.name << " quad " << q;
    }
  }
  EXPECT_EQ(boundary.size(), grouped_quads.size());
  EXPECT_TRUE(boundary == grouped_quads) << "the boundary quads are not the CAD faces' quads";
}

TEST_P(CadExample, NamingThePairByHandGivesTheSameMesh) {
  const Example& ex = GetParam();
  const CadSweepResult& a = swept(ex.stem).result;
  CadSweepSpec spec;
  spec.file = cad_file(ex.stem);
  for (const CadVolumeClass& c : a.classification.volumes)
    spec.volumes[c.name] = CadVolumeChoice{std::to_string(c.source), std::to_string(c.target), 0};
  const CadSweepResult b = sweep_cad(spec);
  for (const CadVolumeClass& c : b.classification.volumes) EXPECT_TRUE(c.chosen_by_user) << c.name;
  ASSERT_EQ(a.mesh.n_nodes(), b.mesh.n_nodes());
  ASSERT_EQ(a.mesh.n_hexes(), b.mesh.n_hexes());
  for (std::size_t i = 0; i < a.classification.volumes.size(); ++i) {
    EXPECT_EQ(a.classification.volumes[i].source, b.classification.volumes[i].source);
    EXPECT_EQ(a.classification.volumes[i].target, b.classification.volumes[i].target);
  }
  const auto sorted = [](std::vector<Vec3> x) {
    std::sort(x.begin(), x.end(), [](const Vec3& p, const Vec3& q) {
      return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
    });
    return x;
  };
  const std::vector<Vec3> xa = sorted(a.mesh.nodes), xb = sorted(b.mesh.nodes);
  double worst = 0.0;
  for (std::size_t i = 0; i < xa.size(); ++i) worst = std::max(worst, (xa[i] - xb[i]).cwiseAbs().maxCoeff());
  EXPECT_LE(worst, 1e-12) << ex.stem << ": sorted node coordinates differ";
  EXPECT_EQ(a.mesh.hexes, b.mesh.hexes) << "same connectivity";
}

TEST_P(CadExample, AssemblyNodesAreSharedAndSharedFacesJoinOneHexOfEachVolume) {
  const Example& ex = GetParam();
  const CadSweepResult& r = swept(ex.stem).result;
  const HexMesh& m = r.mesh;
  const CadTopology& topo = r.classification.topology;
  // No two nodes closer than 1e-9 of the model size (a hash grid of that cell size).
  const double tol = 1e-9 * topo.model_size;
  struct KeyHash {
    std::size_t operator()(const std::array<long long, 3>& k) const {
      return std::hash<long long>()(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
    }
  };
  std::unordered_map<std::array<long long, 3>, std::vector<std::size_t>, KeyHash> grid;
  const auto cell = [&](const Vec3& p) {
    return std::array<long long, 3>{static_cast<long long>(std::floor(p.x() / tol)),
                                    static_cast<long long>(std::floor(p.y() / tol)),
                                    static_cast<long long>(std::floor(p.z() / tol))};
  };
  for (std::size_t i = 0; i < m.nodes.size(); ++i) grid[cell(m.nodes[i])].push_back(i);
  std::size_t close_pairs = 0;
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    const std::array<long long, 3> c = cell(m.nodes[i]);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (std::size_t j : it->second)
            if (j > i && (m.nodes[i] - m.nodes[j]).norm() < tol) {
              if (close_pairs < 5) ADD_FAILURE() << "nodes " << i << " and " << j << " coincide";
              ++close_pairs;
            }
        }
  }
  EXPECT_EQ(close_pairs, 0u);
  const std::set<int> shared = shared_faces_of(topo);
  if (ex.pins == 0) {
    EXPECT_EQ(shared, ex.shared_faces);
  }
  if (shared.empty()) return;

  // Each shared face's quads are faces of exactly two hexes, one of each volume holding it.
  const std::map<FaceKey, std::vector<Index> > hf = hex_faces(m);
  for (int f : shared) {
    std::vector<std::size_t> vols;
    for (std::size_t i = 0; i < topo.volumes.size(); ++i)
      if (std::count(topo.volumes[i].faces.begin(), topo.volumes[i].faces.end(), f)) vols.push_back(i);
    ASSERT_EQ(vols.size(), 2u) << "face " << f;
    const std::size_t b0 = volume_index(r.classification, topo.volumes[vols[0]].tag),
                      b1 = volume_index(r.classification, topo.volumes[vols[1]].tag);
    auto g = std::find(r.surface_face.begin(), r.surface_face.end(), f);
    ASSERT_NE(g, r.surface_face.end()) << "no group for shared face " << f;
    const FaceGroup& grp = m.surfaces[static_cast<std::size_t>(g - r.surface_face.begin())];
    ASSERT_FALSE(grp.quads.empty());
    for (const Quad& q : grp.quads) {
      auto it = hf.find(key_of(q));
      ASSERT_NE(it, hf.end()) << "a quad of shared face " << f << " is no hex face";
      ASSERT_EQ(it->second.size(), 2u) << "a quad of shared face " << f;
      const std::set<Index> blocks{block_of(m, static_cast<std::size_t>(it->second[0])),
                                   block_of(m, static_cast<std::size_t>(it->second[1]))};
      EXPECT_EQ(blocks, (std::set<Index>{static_cast<Index>(b0), static_cast<Index>(b1)})) << "face " << f;
    }
  }
}

#ifdef RIGIDSWEEP_TEST_GMSH_API
/// Gmsh's own view of the file: imported and, with several volumes, fragmented as the library does.
class GmshModel {
public:
  explicit GmshModel(const std::string& file) {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 0);
    gmsh::model::add("check");
    gmsh::vectorpair shapes;
    gmsh::model::occ::importShapes(file, shapes, true);
    gmsh::model::occ::synchronize();
    gmsh::vectorpair vols;
    gmsh::model::getEntities(vols, 3);
    if (vols.size() > 1) {
      gmsh::vectorpair object{vols.front()}, tool(vols.begin() + 1, vols.end()), out;
      std::vector<gmsh::vectorpair> map;
      gmsh::model::occ::fragment(object, tool, out, map);
      gmsh::model::occ::synchronize();
    }
    double x0, y0, z0, x1, y1, z1;
    gmsh::model::getBoundingBox(-1, -1, x0, y0, z0, x1, y1, z1);
    size = std::sqrt((x1 - x0) * (x1 - x0) + (y1 - y0) * (y1 - y0) + (z1 - z0) * (z1 - z0));
  }
  ~GmshModel() { gmsh::finalize(); }
  GmshModel(const GmshModel&) = delete;
  GmshModel& operator=(const GmshModel&) = delete;

  std::set<int> faces_of(int volume) const {
    gmsh::vectorpair out;
    gmsh::model::getBoundary({{3, volume}}, out, false, false, false);
    std::set<int> s;
    for (const auto& [d, t] : out) s.insert(std::abs(t));
    return s;
  }
  double size = 0.0;
};

TEST_P(CadExample, EveryCadFaceGroupNodeLiesOnItsCadFaceByGmshsClosestPoint) {
  const Example& ex = GetParam();
  const CadSweepResult& r = swept(ex.stem).result;  // the library's Gmsh session has ended
  const HexMesh& m = r.mesh;
  try {
    GmshModel g(cad_file(ex.stem));
    EXPECT_NEAR(g.size, r.classification.topology.model_size, 1e-9 * g.size);
    // The same tags as the library's topology: the closest points are taken on the same faces.
    for (const CadVolume& v : r.classification.topology.volumes)
      EXPECT_EQ(g.faces_of(v.tag), std::set<int>(v.faces.begin(), v.faces.end())) << "volume " << v.tag;
    const double tol = 1e-7 * g.size;
    std::size_t checked = 0;
    for (std::size_t k = 0; k < m.surfaces.size(); ++k) {
      const int f = r.surface_face[k];
      if (f == 0) continue;
      std::set<Index> ids;
      for (const Quad& q : m.surfaces[k].quads) ids.insert(q.begin(), q.end());
      std::vector<double> coords, closest, uv;
      for (Index i : ids) {
        const Vec3& p = m.nodes[static_cast<std::size_t>(i)];
        coords.insert(coords.end(), {p.x(), p.y(), p.z()});
      }
      gmsh::model::getClosestPoint(2, f, coords, closest, uv);
      ASSERT_EQ(closest.size(), coords.size());
      double worst = 0.0;
      std::size_t worst_at = 0, off = 0;
      for (std::size_t n = 0; n < ids.size(); ++n) {
        const double d =
            std::sqrt((coords[3 * n] - closest[3 * n]) * (coords[3 * n] - closest[3 * n]) +
                      (coords[3 * n + 1] - closest[3 * n + 1]) * (coords[3 * n + 1] - closest[3 * n + 1]) +
                      (coords[3 * n + 2] - closest[3 * n + 2]) * (coords[3 * n + 2] - closest[3 * n + 2]));
        if (d > tol) ++off;
        if (d > worst) {
          worst = d;
          worst_at = n;
        }
      }
      EXPECT_EQ(off, 0u) << ex.stem << " face " << f << " (" << m.surfaces[k].name << "): " << off << " of "
                         << ids.size() << " nodes farther than " << tol << "; worst " << worst << " at ("
                         << coords[3 * worst_at] << ", " << coords[3 * worst_at + 1] << ", "
                         << coords[3 * worst_at + 2] << ")";
      checked += ids.size();
    }
    EXPECT_GT(checked, 0u);
  } catch (const std::string& e) {
    FAIL() << "Gmsh: " << e;
  }
}
#endif

INSTANTIATE_TEST_SUITE_P(Examples, CadExample, ::testing::ValuesIn(examples()),
                         [](const ::testing::TestParamInfo<Example>& i) { return i.param.stem; });

TEST(CadSweepBadInput, BoxWithABossIsRefusedNamingTheVolumeAndTheFace) {
  CadSweepSpec spec;
  spec.file = cad_file("box_boss");
  const CadClassification cls = classify_cad(spec);
  ASSERT_EQ(cls.volumes.size(), 1u);
  EXPECT_EQ(cls.volumes[0].name, "box_boss");
  EXPECT_FALSE(cls.volumes[0].sweepable);
  EXPECT_NE(cls.volumes[0].reason.find("face 2 "), std::string::npos) << cls.volumes[0].reason;
  try {
    sweep_cad(spec);
    ADD_FAILURE() << "box_boss.step was swept";
  } catch (const InvalidInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'box_boss'"), std::string::npos) << m;
    EXPECT_NE(m.find("face 2 "), std::string::npos) << m;
    EXPECT_NE(m.find("cannot be swept"), std::string::npos) << m;
  }
}

TEST(CadSweepChoice, ChoosingTheTubesSourceTurnsTheRodToo) {
  // The tube from z = 0 (face 6, as examples/cad/README.md has it), the rod left free: the rod
  // must follow through their shared side face 1 (it used to be swept the other way, and the
  // sweep stopped with "node 0 of linking face 1 is not a node of the source mesh").
  CadSweepSpec spec;
  spec.file = cad_file("rod_in_tube");
  spec.volumes["tube"].source = "6";
  const CadSweepResult r = sweep_cad(spec);
  ASSERT_EQ(r.classification.volumes.size(), 2u);
  for (const CadVolumeClass& c : r.classification.volumes)
    EXPECT_EQ(c.source, c.name == "rod" ? 3 : 6) << c.name;
  EXPECT_EQ(r.volumes[0].hexes + r.volumes[1].hexes, r.mesh.n_hexes());
  // The same mesh as the automatic one, up to the direction of the layers.
  const CadSweepResult& a = swept("rod_in_tube").result;
  EXPECT_EQ(a.mesh.n_hexes(), r.mesh.n_hexes());
  EXPECT_EQ(a.mesh.n_nodes(), r.mesh.n_nodes());
}

TEST(CadSweepBadInput, MissingFileIsAnIoErrorNamingIt) {
  CadSweepSpec spec;
  spec.file = (fs::temp_directory_path() / "rigidsweep_no_such_part.step").string();
  try {
    sweep_cad(spec);
    ADD_FAILURE() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(spec.file), std::string::npos) << e.what();
  }
}

TEST(CadSweepBadInput, LayerConflictInTheRodAndTubeNamesBothVolumes) {
  CadSweepSpec spec;
  spec.file = cad_file("rod_in_tube");
  spec.volumes["rod"].layers = 10;
  spec.volumes["tube"].layers = 20;
  try {
    sweep_cad(spec);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'rod'"), std::string::npos) << m;
    EXPECT_NE(m.find("'tube'"), std::string::npos) << m;
    // The edge they meet along: a side curve of the shared face 1 (the rod's side).
    EXPECT_NE(m.find("a side of face 1 in both"), std::string::npos) << m;
  }
  // Agreeing counts are honoured.
  spec.volumes["rod"].layers = 7;
  spec.volumes["tube"].layers = 7;
  const CadSweepResult r = sweep_cad(spec);
  for (const CadVolumeReport& v : r.volumes) {
    EXPECT_EQ(v.layers, 7) << v.classification.name;
    EXPECT_EQ(v.hexes, 7 * v.source_quads);
  }
}

#endif  // RIGIDSWEEP_HAVE_GMSH

}  // namespace
}  // namespace rigidsweep

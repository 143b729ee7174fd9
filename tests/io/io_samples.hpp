#pragma once
// Procedural meshes shared by the io tests and the sample writer (no GoogleTest here).
#include <cmath>
#include <cstdint>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <vector>

namespace rstest {

using namespace rigidsweep;

/// Irregular coordinates so that a round trip is bit-exact only if 17 digits are kept.
inline Vec2 jitter(int i, int j) {
  return Vec2(i / 3.0 + 0.013 * std::sin(1.7 * i + 0.3 * j), j / 7.0 + 0.011 * std::cos(0.9 * i - 1.3 * j));
}

inline PolyMesh2 quad_grid(int nx, int ny) {
  PolyMesh2 m;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) m.points.push_back(jitter(i, j));
  }
  auto id = [&](int i, int j) { return static_cast<Index>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i)
      m.faces.push_back(Face::quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)));
  }
  return m;
}

inline PolyMesh2 tri_grid(int nx, int ny) {
  PolyMesh2 q = quad_grid(nx, ny);
  PolyMesh2 m;
  m.points = q.points;
  for (const Face& f : q.faces) {
    m.faces.push_back(Face::tri(f[0], f[1], f[2]));
    m.faces.push_back(Face::tri(f[0], f[2], f[3]));
  }
  return m;
}

/// Quads with some cells split into triangles, so face sizes alternate in runs.
inline PolyMesh2 mixed_grid(int nx, int ny) {
  PolyMesh2 q = quad_grid(nx, ny);
  PolyMesh2 m;
  m.points = q.points;
  for (std::size_t k = 0; k < q.faces.size(); ++k) {
    const Face& f = q.faces[k];
    if (k % 3 == 1) {
      m.faces.push_back(Face::tri(f[0], f[1], f[2]));
      m.faces.push_back(Face::tri(f[0], f[2], f[3]));
    } else {
      m.faces.push_back(f);
    }
  }
  return m;
}

/// Non-contiguous, unordered tags as Gmsh files may carry.
inline void add_sparse_ids(PolyMesh2& m) {
  m.point_ids.clear();
  m.face_ids.clear();
  const std::size_t n = m.points.size();
  for (std::size_t i = 0; i < n; ++i) m.point_ids.push_back(17 + 3 * static_cast<std::int64_t>(n - 1 - i));
  for (std::size_t f = 0; f < m.faces.size(); ++f)
    m.face_ids.push_back(static_cast<std::int64_t>(50 + 3 * f) + (f % 2 ? 1 : 0) * 100000);
}

/// An nx x ny x nz box of hexes (positively oriented, VTK order) with the groups a sweep writes.
inline HexMesh hex_box(int nx, int ny, int nz) {
  HexMesh m;
  auto id = [&](int i, int j, int k) { return static_cast<Index>((k * (ny + 1) + j) * (nx + 1) + i); };
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j <= ny; ++j) {
      for (int i = 0; i <= nx; ++i) {
        const Vec2 p = jitter(i, j);
        m.nodes.emplace_back(p.x(), p.y(), k * 0.37 + 0.001 * std::sin(i + 2.0 * j));
      }
    }
  }
  FaceGroup source{"source", {}, {}, {}}, target{"target", {}, {}, {}}, side{"side", {}, {}, {}};
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const Index e = static_cast<Index>(m.hexes.size());
        m.hexes.push_back({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                           id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
                           id(i, j + 1, k + 1)});
        m.layer.push_back(k);
        m.block.push_back(i < nx / 2 ? 0 : 1);
        const Hex& h = m.hexes.back();
        auto add = [&](FaceGroup& g, int lf) {
          Quad q;
          for (int c = 0; c < 4; ++c)
            q[static_cast<std::size_t>(c)] = h[static_cast<std::size_t>(
                hex_local_faces[static_cast<std::size_t>(lf)][static_cast<std::size_t>(c)])];
          g.quads.push_back(q);
          g.hex.push_back(e);
          g.local_face.push_back(lf);
        };
        if (k == 0) add(source, 4);
        if (k == nz - 1) add(target, 5);
        if (j == 0) add(side, 0);
        if (i == nx - 1) add(side, 1);
        if (j == ny - 1) add(side, 2);
        if (i == 0) add(side, 3);
      }
    }
  }
  m.surfaces = {source, target, side};
  m.node_sets.push_back({"corner", {id(0, 0, 0), id(nx, ny, nz)}});
  CellField q{"quality", {}};
  for (std::size_t e = 0; e < m.hexes.size(); ++e) q.values.push_back(1.0 / (3.0 + static_cast<double>(e)));
  m.cell_fields.push_back(q);
  return m;
}

/// hex_box with two named blocks, "rod" (i < nx/2) and "tube" (the rest), interleaved in hex order
/// (one run of each per row), and a face group on the internal interface between them (each quad
/// given by the rod hex it bounds), as a CAD sweep of several volumes writes them.
inline HexMesh two_block_box(int nx, int ny, int nz) {
  HexMesh m = hex_box(nx, ny, nz);
  m.block_names = {"rod", "tube"};
  FaceGroup iface{"rod_tube", {}, {}, {}};
  for (std::size_t e = 0; e < m.hexes.size(); ++e) {
    if (static_cast<int>(e) % nx != nx / 2 - 1) continue;  // hex e sits at i = e mod nx
    Quad q;
    for (int c = 0; c < 4; ++c)
      q[static_cast<std::size_t>(c)] =
          m.hexes[e][static_cast<std::size_t>(hex_local_faces[1][static_cast<std::size_t>(c)])];
    iface.quads.push_back(q);
    iface.hex.push_back(static_cast<Index>(e));
    iface.local_face.push_back(1);
  }
  m.surfaces.push_back(iface);
  return m;
}

}  // namespace rstest

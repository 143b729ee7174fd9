#pragma once
// One planar-and-hex reader target per format: the bytes are read both as a planar mesh and (for
// the formats that hold hexes) as a hex mesh; a planar mesh that reads is then validated, which
// exercises the topology checks on arbitrary element soup.
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/topology.hpp>

#include "fuzz_common.hpp"

namespace rigidsweep::fuzz {

inline void check_poly(const PolyMesh2& m) {
  const Index n = m.n_vertices();
  for (const Face& f : m.faces) {
    for (int k = 0; k < 4; ++k) {
      if (k == 3 && f[k] == -1) break;
      fuzz_require(f[k] >= 0 && f[k] < n, "a reader returned a face with a vertex out of range");
    }
  }
  for (const Vec2& p : m.points) fuzz_require(p.allFinite(), "a reader returned a non-finite point");
}

inline void check_hex(const HexMesh& m) {
  const Index n = m.n_nodes();
  for (const Hex& h : m.hexes) {
    for (Index v : h) fuzz_require(v >= 0 && v < n, "a reader returned a hex with a node out of range");
  }
  for (const Vec3& p : m.nodes) fuzz_require(p.allFinite(), "a reader returned a non-finite node");
  for (const FaceGroup& g : m.surfaces) {
    for (const Quad& q : g.quads) {
      for (Index v : q) fuzz_require(v >= 0 && v < n, "a reader returned a group quad out of range");
    }
    for (Index h : g.hex)
      fuzz_require(h >= -1 && h < m.n_hexes(), "a reader returned a group hex out of range");
  }
}

inline int read_mesh_bytes(const std::uint8_t* data, std::size_t size, MeshFormat format, bool hex) {
  const std::string bytes = as_string(data, size);
  expect_clean([&] {
    PolyMesh2 m = read_poly_mesh_from_memory(bytes, format, "fuzz");
    check_poly(m);
    validate_mesh(m);
  });
  if (hex) {
    expect_clean([&] { check_hex(read_hex_mesh_from_memory(bytes, format, "fuzz")); });
  }
  return 0;
}

}  // namespace rigidsweep::fuzz

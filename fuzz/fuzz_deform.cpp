// libFuzzer target: the deform front end as the CLI drives it -- validate_mesh(), then deform()
// with the handles and options the bytes choose. The bytes, in order (missing bytes read as 0):
//   nx, ny            grid of (1 + b % 6) cells each way, unit cells
//   shape             bit 0: split quads into triangles; bit 1: perturb vertices (below);
//                     bit 2: mirror the mesh (clockwise faces: validate_mesh flips them)
//   [perturbation]    with bit 1: one (dx, dy) int8 pair per vertex, up to 0.6 cells
//   7 option bytes    method, constraints + formulation + reference, weights/model/diagonals/
//                     initial guess/Anderson, Anderson depth, ω, soft weight, iterations (1..16)
//   scale             handle offsets are int8 / 16 · 10^(scale % 40 - 8): up to ~1e31 cells
//   count             0..7 handles, each: vertex (uint8, may be out of range), dx, dy (int8)
// Invariant: a deform() that returns (does not throw) gives one finite position per vertex.
#include <cmath>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <vector>

#include "fuzz_common.hpp"

namespace {

class Bytes {
public:
  Bytes(const std::uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::uint8_t u8() { return i_ < n_ ? d_[i_++] : 0; }
  int s8() { return static_cast<int>(static_cast<std::int8_t>(u8())); }

private:
  const std::uint8_t* d_;
  std::size_t n_;
  std::size_t i_ = 0;
};

rigidsweep::PolyMesh2 make_mesh(Bytes& b) {
  using namespace rigidsweep;
  const Index nx = 1 + b.u8() % 6, ny = 1 + b.u8() % 6;
  const std::uint8_t shape = b.u8();
  PolyMesh2 m = make_grid(nx, ny, Vec2(0.0, 0.0), Vec2(static_cast<double>(nx), static_cast<double>(ny)));
  if (shape & 1) {
    std::vector<Face> tris;
    for (std::size_t f = 0; f < m.faces.size(); ++f) {
      const Face& q = m.faces[f];
      if (f % 2 == 0) {  // alternate the diagonals
        tris.push_back(Face::tri(q[0], q[1], q[2]));
        tris.push_back(Face::tri(q[0], q[2], q[3]));
      } else {
        tris.push_back(Face::tri(q[0], q[1], q[3]));
        tris.push_back(Face::tri(q[1], q[2], q[3]));
      }
    }
    m.faces = tris;
  }
  if (shape & 2) {
    for (Vec2& p : m.points) p += Vec2(0.6 * b.s8() / 128.0, 0.6 * b.s8() / 128.0);
  }
  if (shape & 4) {
    for (Vec2& p : m.points) p.x() = -p.x();
  }
  return m;
}

rigidsweep::DeformOptions make_options(Bytes& b) {
  using namespace rigidsweep;
  DeformOptions o;
  o.method = static_cast<Method>(b.u8() % 6);
  const std::uint8_t modes = b.u8();
  o.constraints = (modes & 1) ? ConstraintMode::soft : ConstraintMode::hard;
  o.formulation = static_cast<Formulation>((modes >> 1) % 3);
  o.reference = static_cast<Reference>((modes >> 3) % 3);
  const std::uint8_t flags = b.u8();
  o.elastic_weights = (flags & 1) ? ElasticWeights::uniform : ElasticWeights::cotangent;
  o.elastic_model = (flags & 2) ? ElasticModel::rigid : ElasticModel::area;
  o.quad_diagonals = (flags & 4) != 0;
  o.initial = static_cast<InitialGuess>((flags >> 3) % 4);
  o.anderson = (flags & 32) != 0;
  o.anderson_depth = 1 + b.u8() % 8;
  o.omega = std::pow(10.0, (static_cast<int>(b.u8()) - 128) / 32.0);       // 1e-4 .. 1e4
  o.soft_weight = std::pow(10.0, (static_cast<int>(b.u8()) - 64) / 16.0);  // 1e-4 .. 1e12
  o.max_iterations = 1 + b.u8() % 16;
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace rigidsweep;
  Bytes b(data, size);
  PolyMesh2 mesh = make_mesh(b);
  const DeformOptions options = make_options(b);
  const double scale = std::pow(10.0, static_cast<int>(b.u8() % 40) - 8);
  std::vector<Handle> handles(b.u8() % 8);
  for (Handle& h : handles) {
    h.vertex = b.u8();
    const Vec2 rest =
        h.vertex < mesh.n_vertices() ? mesh.points[static_cast<std::size_t>(h.vertex)] : Vec2::Zero();
    h.position = rest + scale * Vec2(b.s8() / 16.0, b.s8() / 16.0);
  }
  fuzz::expect_clean([&] {
    validate_mesh(mesh);
    const DeformResult r = deform(mesh, handles, options);
    fuzz::fuzz_require(r.positions.size() == mesh.points.size(),
                       "deform() returned the wrong number of positions");
    for (const Vec2& p : r.positions) {
      fuzz::fuzz_require(p.allFinite(), "deform() returned a non-finite position without an error");
    }
    fuzz::fuzz_require(
        r.inverted_count >= 0 && r.inverted_elements.size() <= static_cast<std::size_t>(r.inverted_count),
        "deform() counted fewer inverted elements than it listed");
    for (Index e : r.inverted_elements) {
      fuzz::fuzz_require(e >= 0 && e < mesh.n_faces(), "deform() listed an inverted element out of range");
    }
  });
  return 0;
}

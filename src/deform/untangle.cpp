// Untangling (docs/UNTANGLE.md): boundary obstruction checks, a local kernel pass and the global
// foldover-free energy of Garanzha, Kaporin, Kudryavtseva, Protais, Ray, Sokolov (ACM TOG 40(4),
// 2021) minimised by Newton's method with per-element positive-semidefinite Hessians.
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/planar.hpp>

#include <Eigen/LU>
#include <Eigen/CholmodSupport>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <numeric>
#include <unordered_set>
#include <utility>
#include "util/disjoint_sets.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

using util::sz;

double orient(const Vec2& a, const Vec2& b, const Vec2& c) { return cross2(b - a, c - a); }

/// A corner triple (p, n, q): the corner vertex, the next and the previous vertex of the face. It
/// is valid iff the triangle (p, n, q) is counter-clockwise. A triangle has one distinct triple.
struct Triple {
  Index p, n, q;
};
int n_triples(const Face& f) { return f.size() == 3 ? 1 : 4; }
Triple triple(const Face& f, int k) { return {f[k], f.next(k), f.prev(k)}; }

bool triple_valid(const Triple& t, std::span<const Vec2> x) {
  return orient(x[sz(t.p)], x[sz(t.n)], x[sz(t.q)]) > 0.0;  // false for NaN too
}

bool face_valid(const Face& f, std::span<const Vec2> x) {
  for (int k = 0; k < n_triples(f); ++k)
    if (!triple_valid(triple(f, k), x)) return false;
  return true;
}

std::vector<Index> invalid_faces(const PolyMesh2& mesh, std::span<const Vec2> x) {
  std::vector<Index> bad;
  for (Index f = 0; f < mesh.n_faces(); ++f)
    if (!face_valid(mesh.faces[sz(f)], x)) bad.push_back(f);
  return bad;
}

double min_quality(const PolyMesh2& mesh, std::span<const Vec2> x) {
  double q = kInf;
  for (const Face& f : mesh.faces) q = std::min(q, planar_scaled_jacobian(f, x));
  return mesh.faces.empty() ? 0.0 : q;
}

/// Interior angle (degrees, in [0, 360)) of the corner p between its next n and previous q.
double corner_angle_deg(const Vec2& p, const Vec2& n, const Vec2& q) {
  double a = std::atan2(cross2(n - p, q - p), (n - p).dot(q - p)) * 180.0 / std::numbers::pi;
  return a < 0.0 ? a + 360.0 : a;
}

std::string face_vertices(const Face& f) {
  return f.size() == 3 ? fmt::format("{} {} {}", f[0], f[1], f[2])
                       : fmt::format("{} {} {} {}", f[0], f[1], f[2], f[3]);
}

// ---- adjacency ------------------------------------------------------------------------------

/// Faces around each vertex in compressed form.
struct VertexFaces {
  std::vector<Index> start;  // n_vertices + 1
  std::vector<Index> faces;
  std::span<const Index> of(Index v) const {
    return {faces.data() + start[sz(v)], static_cast<std::size_t>(start[sz(v) + 1] - start[sz(v)])};
  }
};

VertexFaces vertex_faces(const PolyMesh2& mesh) {
  VertexFaces vf;
  vf.start.assign(sz(mesh.n_vertices()) + 1, 0);
  for (const Face& f : mesh.faces)
    for (int k = 0; k < f.size(); ++k) ++vf.start[sz(f[k]) + 1];
  std::partial_sum(vf.start.begin(), vf.start.end(), vf.start.begin());
  vf.faces.resize(sz(vf.start.back()));
  std::vector<Index> fill(vf.start.begin(), vf.start.end() - 1);
  for (Index i = 0; i < mesh.n_faces(); ++i) {
    const Face& f = mesh.faces[sz(i)];
    for (int k = 0; k < f.size(); ++k) vf.faces[sz(fill[sz(f[k])]++)] = i;
  }
  return vf;
}

std::uint64_t edge_key(Index a, Index b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

struct BoundaryEdge {
  Index a, b, face;
};

/// Directed face edges a -> b without a twin b -> a: the boundary, mesh on the left.
std::vector<BoundaryEdge> boundary_edges(const PolyMesh2& mesh) {
  std::unordered_set<std::uint64_t> directed;
  directed.reserve(mesh.faces.size() * 8);
  for (const Face& f : mesh.faces)
    for (int k = 0; k < f.size(); ++k) directed.insert(edge_key(f[k], f.next(k)));
  std::vector<BoundaryEdge> out;
  for (Index i = 0; i < mesh.n_faces(); ++i) {
    const Face& f = mesh.faces[sz(i)];
    for (int k = 0; k < f.size(); ++k)
      if (!directed.contains(edge_key(f.next(k), f[k]))) out.push_back({f[k], f.next(k), i});
  }
  return out;
}

// ---- input checks -----------------------------------------------------------------------------

std::vector<char> check_and_mask(const PolyMesh2& mesh, std::span<const Vec2> x, std::span<const Index> fixed) {
  const Index n = mesh.n_vertices();
  if (static_cast<Index>(x.size()) != n)
    throw InvalidInputError(fmt::format("untangle: {} positions given for a mesh of {} vertices", x.size(), n));
  for (Index i = 0; i < mesh.n_faces(); ++i) {
    const Face& f = mesh.faces[sz(i)];
    for (int k = 0; k < f.size(); ++k)
      if (f[k] < 0 || f[k] >= n)
        throw InvalidMeshError(fmt::format("face {} refers to vertex {}, but the mesh has {} vertices", i, f[k], n), i,
                               f[k]);
  }
  for (Index v = 0; v < n; ++v)
    if (!x[sz(v)].allFinite())
      throw InvalidInputError(fmt::format("untangle: vertex {} has a non-finite position", v));
  std::vector<char> mask(sz(n), 0);
  for (Index v : fixed) {
    if (v < 0 || v >= n)
      throw InvalidInputError(fmt::format("untangle: fixed vertex {} out of range (mesh has {} vertices)", v, n));
    mask[sz(v)] = 1;
  }
  return mask;
}

// ---- star kernel (local pass, empty-kernel check) ----------------------------------------------

/// The positions of v that make every corner triple of v's faces that contains v valid form an
/// intersection of open half-planes: for the triple (v, a, b) in counter-clockwise order, v must lie
/// strictly left of the line a -> b. Returns the kernel polygon (clipped by a box around the star).
std::vector<Vec2> star_kernel(const PolyMesh2& mesh, const VertexFaces& vf, std::span<const Vec2> x, Index v) {
  std::vector<std::pair<Vec2, Vec2>> lines;
  Vec2 lo = Vec2::Constant(kInf), hi = Vec2::Constant(-kInf);
  for (Index fi : vf.of(v)) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k) {
      lo = lo.cwiseMin(x[sz(f[k])]);
      hi = hi.cwiseMax(x[sz(f[k])]);
    }
    for (int k = 0; k < n_triples(f); ++k) {
      const Triple t = triple(f, k);
      if (t.p == v) lines.emplace_back(x[sz(t.n)], x[sz(t.q)]);
      else if (t.n == v) lines.emplace_back(x[sz(t.q)], x[sz(t.p)]);
      else if (t.q == v) lines.emplace_back(x[sz(t.p)], x[sz(t.n)]);
    }
  }
  if (lines.empty()) return {};
  const Vec2 pad = Vec2::Constant(std::max((hi - lo).norm(), 1e-300));
  lo -= pad;
  hi += pad;
  std::vector<Vec2> poly{lo, Vec2(hi.x(), lo.y()), hi, Vec2(lo.x(), hi.y())};
  std::vector<Vec2> next;
  for (const auto& [a, b] : lines) {
    next.clear();
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Vec2& P = poly[i];
      const Vec2& Q = poly[(i + 1) % poly.size()];
      const double sP = orient(a, b, P), sQ = orient(a, b, Q);
      if (sP >= 0.0) next.push_back(P);
      if ((sP > 0.0 && sQ < 0.0) || (sP < 0.0 && sQ > 0.0)) next.push_back(P + (Q - P) * (sP / (sP - sQ)));
    }
    poly.swap(next);
    if (poly.size() < 3) return {};
  }
  return poly;
}

/// Centroid of a convex polygon with positive area (relative to its extent), or nothing.
std::optional<Vec2> polygon_centroid(const std::vector<Vec2>& poly) {
  if (poly.size() < 3) return std::nullopt;
  const Vec2 o = poly[0];
  double a2 = 0.0;
  Vec2 c = Vec2::Zero();
  double ext = 0.0;
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    const double t = cross2(poly[i] - o, poly[i + 1] - o);
    a2 += t;
    c += t * (poly[i] + poly[i + 1] - 2.0 * o) / 3.0;
    ext = std::max(ext, (poly[i] - o).squaredNorm());
  }
  if (!(a2 > 1e-24 * ext)) return std::nullopt;
  return Vec2(o + c / a2);
}

bool star_valid_at(const PolyMesh2& mesh, const VertexFaces& vf, std::span<const Vec2> x, Index v) {
  for (Index fi : vf.of(v)) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < n_triples(f); ++k) {
      const Triple t = triple(f, k);
      if ((t.p == v || t.n == v || t.q == v) && !triple_valid(t, x)) return false;
    }
  }
  return true;
}

/// Local pass: moves free vertices of invalid faces to the centroid of their star's kernel. The
/// number of invalid faces never grows (a move only makes corners that contain v valid).
int local_pass(const PolyMesh2& mesh, const VertexFaces& vf, std::vector<Vec2>& x, const std::vector<char>& fixed,
               int passes, std::vector<char>& moved) {
  int moves = 0;
  for (int pass = 0; pass < passes; ++pass) {
    const std::vector<Index> bad = invalid_faces(mesh, x);
    if (bad.empty()) break;
    std::vector<Index> cand;
    for (Index fi : bad) {
      const Face& f = mesh.faces[sz(fi)];
      for (int k = 0; k < f.size(); ++k)
        if (!fixed[sz(f[k])]) cand.push_back(f[k]);
    }
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    int moved_now = 0;
    for (Index v : cand) {
      if (star_valid_at(mesh, vf, x, v)) continue;
      const auto c = polygon_centroid(star_kernel(mesh, vf, x, v));
      if (!c) continue;
      const Vec2 old = x[sz(v)];
      x[sz(v)] = *c;
      if (!star_valid_at(mesh, vf, x, v)) {  // round-off on a sliver kernel
        x[sz(v)] = old;
        continue;
      }
      moved[sz(v)] = 1;
      ++moved_now;
    }
    moves += moved_now;
    if (moved_now == 0) break;
  }
  return moves;
}

// ---- the global energy -------------------------------------------------------------------------

/// One (corner) triangle of the energy: J = X G with X = [x_v0 x_v1 x_v2] (2x3).
struct Simplex {
  std::array<Index, 3> v;
  Eigen::Matrix<double, 3, 2> G;
  double w;
};

/// G for a reference triangle (r0, r1, r2): J = [x1 - x0, x2 - x0] E⁻¹ with E = [r1 - r0, r2 - r0].
Eigen::Matrix<double, 3, 2> gradient_operator(const Vec2& r0, const Vec2& r1, const Vec2& r2) {
  Eigen::Matrix2d E;
  E.col(0) = r1 - r0;
  E.col(1) = r2 - r0;
  Eigen::Matrix<double, 3, 2> M;
  M << -1, -1, 1, 0, 0, 1;
  return M * E.inverse();
}

struct Region {
  std::vector<Index> verts;  // optimised vertices
  std::vector<Index> dof;    // per mesh vertex: slot in verts or -1
  std::vector<Simplex> simplices;
  double weight_sum = 0.0;
  Eigen::SparseMatrix<double> H;             // lower triangle
  std::vector<std::array<int, 21>> hpos;     // per simplex: value slot of local entry (i >= j), -1 if fixed
  std::vector<int> diag;                     // value slot of each diagonal entry
};

void build_simplices(const PolyMesh2& mesh, std::span<const Vec2> x, Region& R, UntangleReference ref) {
  std::vector<Index> faces;
  {
    std::vector<char> in(mesh.faces.size(), 0);
    for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
      const Face& f = mesh.faces[sz(fi)];
      for (int k = 0; k < f.size(); ++k)
        if (R.dof[sz(f[k])] >= 0) in[sz(fi)] = 1;
      if (in[sz(fi)]) faces.push_back(fi);
    }
  }
  // The signed area of the region at x is fixed by its non-optimised vertices: scale the reference
  // to it so det J ≈ 1 on average (the area term then does not fight the boundary).
  double s = 1.0;
  if (ref != UntangleReference::rest) {
    double ax = 0.0, ar = 0.0;
    for (Index fi : faces) {
      ax += signed_area(mesh.faces[sz(fi)], x);
      ar += std::abs(signed_area(mesh.faces[sz(fi)], mesh.points));
    }
    if (ax > 0.0 && ar > 0.0) s = std::sqrt(ax / ar);
  }
  R.simplices.clear();
  R.weight_sum = 0.0;
  const auto& P = mesh.points;
  for (Index fi : faces) {
    const Face& f = mesh.faces[sz(fi)];
    double mean_edge = 0.0;
    for (int k = 0; k < f.size(); ++k) mean_edge += (P[sz(f.next(k))] - P[sz(f[k])]).norm();
    mean_edge *= s / f.size();
    if (!(mean_edge > 0.0)) mean_edge = 1.0;
    if (f.size() == 3) {
      const Vec2 r0 = s * P[sz(f[0])], r1 = s * P[sz(f[1])], r2 = s * P[sz(f[2])];
      const double area = 0.5 * orient(r0, r1, r2);
      const double l0 = (r1 - r0).norm(), l1 = (r2 - r1).norm(), l2 = (r0 - r2).norm();
      // Aspect ratio lmax (l0 + l1 + l2) / (4√3 A), 1 for the equilateral triangle.
      const double aspect = area > 0.0 ? std::max({l0, l1, l2}) * (l0 + l1 + l2) / (4.0 * std::sqrt(3.0) * area) : kInf;
      Simplex S{{f[0], f[1], f[2]}, {}, 0.0};
      if (ref == UntangleReference::ideal || aspect > 10.0) {
        const double l = mean_edge;
        S.G = gradient_operator(Vec2(0, 0), Vec2(l, 0), Vec2(0.5 * l, 0.5 * std::sqrt(3.0) * l));
        S.w = 0.25 * std::sqrt(3.0) * l * l;
      } else {
        S.G = gradient_operator(r0, r1, r2);
        S.w = area;
      }
      R.weight_sum += S.w;
      R.simplices.push_back(S);
    } else {
      bool ideal = ref == UntangleReference::ideal;
      for (int k = 0; k < 4 && !ideal; ++k) {
        const Vec2 a = P[sz(f.next(k))] - P[sz(f[k])], b = P[sz(f.prev(k))] - P[sz(f[k])];
        const double len = a.norm() * b.norm();
        if (!(len > 0.0) || cross2(a, b) < 0.1 * len) ideal = true;  // corner angle outside ~[6°, 174°]
      }
      for (int k = 0; k < 4; ++k) {
        const Triple t = triple(f, k);
        // A corner of three non-optimised vertices is a constant: leave it out (it would only
        // swamp the energy when it is invalid).
        if (R.dof[sz(t.p)] < 0 && R.dof[sz(t.n)] < 0 && R.dof[sz(t.q)] < 0) continue;
        Simplex S{{t.p, t.n, t.q}, {}, 0.0};
        if (ideal) {
          const double l = mean_edge;
          S.G = gradient_operator(Vec2(0, 0), Vec2(l, 0), Vec2(0, l));
          S.w = 0.25 * l * l;  // half the corner triangle: the four sum to the quad's area
        } else {
          const Vec2 rp = s * P[sz(t.p)], rn = s * P[sz(t.n)], rq = s * P[sz(t.q)];
          S.G = gradient_operator(rp, rn, rq);
          S.w = 0.25 * orient(rp, rn, rq);
        }
        R.weight_sum += S.w;
        R.simplices.push_back(S);
      }
    }
  }
  if (!(R.weight_sum > 0.0)) R.weight_sum = 1.0;
}

void build_pattern(Region& R) {
  const int n = static_cast<int>(2 * R.verts.size());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(R.simplices.size() * 21 + sz(n));
  auto gdof = [&](const Simplex& S, int i) -> int {
    const Index d = R.dof[sz(S.v[static_cast<std::size_t>(i / 2)])];
    return d < 0 ? -1 : 2 * d + i % 2;
  };
  for (int i = 0; i < n; ++i) trip.emplace_back(i, i, 0.0);
  for (const Simplex& S : R.simplices)
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j <= i; ++j) {
        const int a = gdof(S, i), b = gdof(S, j);
        if (a >= 0 && b >= 0) trip.emplace_back(std::max(a, b), std::min(a, b), 0.0);
      }
  R.H.resize(n, n);
  R.H.setFromTriplets(trip.begin(), trip.end());
  R.H.makeCompressed();
  auto slot = [&](int r, int c) -> int {
    const int* outer = R.H.outerIndexPtr();
    const int* inner = R.H.innerIndexPtr();
    const int* it = std::lower_bound(inner + outer[c], inner + outer[c + 1], r);
    return static_cast<int>(it - inner);
  };
  R.diag.resize(sz(n));
  for (int i = 0; i < n; ++i) R.diag[sz(i)] = slot(i, i);
  R.hpos.resize(R.simplices.size());
  for (std::size_t s = 0; s < R.simplices.size(); ++s) {
    int e = 0;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j <= i; ++j, ++e) {
        const int a = gdof(R.simplices[s], i), b = gdof(R.simplices[s], j);
        R.hpos[s][static_cast<std::size_t>(e)] = (a >= 0 && b >= 0) ? slot(std::max(a, b), std::min(a, b)) : -1;
      }
  }
}

/// Projects the Hessian of f (w.r.t. vec J = (J00, J01, J10, J11)) onto the PSD cone. It has the
/// form αI + β∇²det + (symmetric, range in span{vec J, vec cof J}); that span has one direction in
/// each eigenspace of ∇²det (conformal / anti-conformal matrices), so in the basis (e+, e-, e+⊥,
/// e-⊥) it is a 2x2 block plus two diagonal entries: closed-form eigenvalues, no iterative solver.
Eigen::Matrix4d project_psd(const Eigen::Matrix4d& H, const Eigen::Matrix2d& J) {
  const double r = 1.0 / std::sqrt(2.0);
  const Eigen::Vector4d p1(r, 0, 0, r), p2(0, r, -r, 0), m1(r, 0, 0, -r), m2(0, r, r, 0);
  const Eigen::Vector4d v(J(0, 0), J(0, 1), J(1, 0), J(1, 1));
  auto split = [](const Eigen::Vector4d& u1, const Eigen::Vector4d& u2, const Eigen::Vector4d& w,
                  Eigen::Vector4d& e, Eigen::Vector4d& eperp) {
    const double c1 = u1.dot(w), c2 = u2.dot(w), nn = std::hypot(c1, c2);
    if (nn > 1e-300) {
      e = (c1 * u1 + c2 * u2) / nn;
      eperp = (-c2 * u1 + c1 * u2) / nn;
    } else {
      e = u1;
      eperp = u2;
    }
  };
  Eigen::Matrix4d W;
  Eigen::Vector4d e0, e1, e2, e3;
  split(p1, p2, v, e0, e2);
  split(m1, m2, v, e1, e3);
  W << e0, e1, e2, e3;
  Eigen::Matrix4d Hw = W.transpose() * H * W;
  // 2x2 block [[a, b], [b, c]]
  const double a = Hw(0, 0), b = 0.5 * (Hw(0, 1) + Hw(1, 0)), c = Hw(1, 1);
  const double mean = 0.5 * (a + c), rad = std::hypot(0.5 * (a - c), b);
  const double l1 = mean + rad, l2 = mean - rad;
  Eigen::Matrix2d B;
  if (l2 >= 0.0) {
    B << a, b, b, c;
  } else if (l1 <= 0.0) {
    B.setZero();
  } else {
    // eigenvector of l1
    Eigen::Vector2d u = (std::abs(a - l2) >= std::abs(c - l2)) ? Eigen::Vector2d(a - l2, b) : Eigen::Vector2d(b, c - l2);
    u.normalize();
    B = l1 * u * u.transpose();
  }
  Eigen::Matrix4d D = Eigen::Matrix4d::Zero();
  D.topLeftCorner<2, 2>() = B;
  D(2, 2) = std::max(Hw(2, 2), 0.0);
  D(3, 3) = std::max(Hw(3, 3), 0.0);
  return W * D * W.transpose();
}

struct Eval {
  double energy = 0.0;   // normalised by the reference area
  double min_det = kInf;
  Index n_bad = 0;       // simplices with det J <= 0
};

/// Energy (and gradient / PSD Hessian into R.H when asked) of the region at x.
Eval evaluate(Region& R, std::span<const Vec2> x, double eps, double lambda, Eigen::VectorXd* grad, bool hessian) {
  Eval out;
  if (grad) grad->setZero(static_cast<Eigen::Index>(2 * R.verts.size()));
  double* hv = hessian ? R.H.valuePtr() : nullptr;
  if (hessian) std::fill(hv, hv + R.H.nonZeros(), 0.0);
  const double inv_w = 1.0 / R.weight_sum;
  Eigen::Vector4d g4;
  Eigen::Matrix4d h4;
  for (std::size_t s = 0; s < R.simplices.size(); ++s) {
    const Simplex& S = R.simplices[s];
    Eigen::Matrix2d J = x[sz(S.v[0])] * S.G.row(0) + x[sz(S.v[1])] * S.G.row(1) + x[sz(S.v[2])] * S.G.row(2);
    const double det = J.determinant();
    out.min_det = std::min(out.min_det, det);
    if (!(det > 0.0)) ++out.n_bad;
    const double f = detail::untangle_energy(J, eps, lambda, grad ? &g4 : nullptr, hessian ? &h4 : nullptr);
    const double w = S.w * inv_w;
    out.energy += w * f;
    if (grad) {
      Eigen::Matrix2d dJ;
      dJ << g4(0), g4(1), g4(2), g4(3);
      for (int k = 0; k < 3; ++k) {
        const Index d = R.dof[sz(S.v[static_cast<std::size_t>(k)])];
        if (d < 0) continue;
        const Eigen::Vector2d gk = w * (dJ * S.G.row(k).transpose());
        (*grad)(2 * d) += gk(0);
        (*grad)(2 * d + 1) += gk(1);
      }
    }
    if (hessian) {
      const Eigen::Matrix4d Hp = w * project_psd(h4, J);
      // H_x[(k,d),(l,e)] = Σ_{j,j'} Hp[(d,j),(e,j')] G(k,j) G(l,j')
      Eigen::Matrix<double, 6, 6> Hx;
      for (int d = 0; d < 2; ++d)
        for (int e = 0; e < 2; ++e) {
          const Eigen::Matrix3d blk = S.G * Hp.block<2, 2>(2 * d, 2 * e) * S.G.transpose();
          for (int k = 0; k < 3; ++k)
            for (int l = 0; l < 3; ++l) Hx(2 * k + d, 2 * l + e) = blk(k, l);
        }
      int e = 0;
      const auto& pos = R.hpos[s];
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j <= i; ++j, ++e)
          if (pos[static_cast<std::size_t>(e)] >= 0) hv[pos[static_cast<std::size_t>(e)]] += Hx(i, j);
    }
  }
  return out;
}

/// Sparse Cholesky of the Newton matrix: Eigen's simplicial LDLᵀ for small regions, CHOLMOD's
/// supernodal LLᵀ for large ones (where it was about twice as fast here).
class NewtonSolver {
public:
  explicit NewtonSolver(bool supernodal) : supernodal_(supernodal) {}
  void analyze(const Eigen::SparseMatrix<double>& H) {
    if (supernodal_) cholmod_.analyzePattern(H);
    else ldlt_.analyzePattern(H);
  }
  bool factorize(const Eigen::SparseMatrix<double>& H) {
    if (supernodal_) {
      cholmod_.factorize(H);
      return cholmod_.info() == Eigen::Success;
    }
    ldlt_.factorize(H);
    return ldlt_.info() == Eigen::Success;
  }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) {
    if (supernodal_) return cholmod_.solve(b);
    return ldlt_.solve(b);
  }

private:
  bool supernodal_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> cholmod_;
};

enum class RegionStop { converged, not_converged, interrupted, time_limit };

struct RegionOutcome {
  RegionStop stop = RegionStop::not_converged;
  double energy = 0.0;
};

struct Budget {
  Clock::time_point t0;
  double max_seconds = 0.0;
  bool out() const {
    return max_seconds > 0.0 && util::seconds_since(t0) > max_seconds;
  }
};

/// The outer loop of Garanzha et al. 2021 (their ε update) around damped Newton iterations.
/// patience > 0: give up once the count of non-positive triangles has not fallen for that many
/// outer iterations (a partial region that its frozen surroundings make infeasible).
RegionOutcome solve_region(const PolyMesh2& mesh, std::vector<Vec2>& x, Region& R, const UntangleOptions& opt,
                           const Budget& budget, UntangleResult& res, int patience) {
  RegionOutcome out;
  const std::size_t m = R.verts.size();
  if (m == 0 || R.simplices.empty()) return out;
  build_pattern(R);
  const bool supernodal = opt.linear_solver == UntangleLinearSolver::cholmod ||
                          (opt.linear_solver == UntangleLinearSolver::automatic &&
                           static_cast<Index>(m) >= opt.cholmod_min_vertices);
  NewtonSolver ldlt(supernodal);
  ldlt.analyze(R.H);
  Eigen::VectorXd g, step;
  std::vector<Vec2> x0(m);
  const double lambda = opt.lambda;

  Eval ev = evaluate(R, x, opt.epsilon_floor, lambda, nullptr, false);
  // ε⁰: the paper starts at 1 (det J is relative to the reference, so ~1); a start far from the
  // reference (det J of -1000 after a random or collapsed guess) needs a larger one, or the first
  // regularised problem is already a barrier that freezes the fold (docs/UNTANGLE.md).
  double eps = ev.min_det > 0.0 ? opt.epsilon_floor : std::max(1.0, -0.1 * ev.min_det);
  Index best_bad = std::numeric_limits<Index>::max();
  int stalled = 0;
  for (int outer = 0; outer < opt.max_outer; ++outer) {
    const double e_prev = evaluate(R, x, eps, lambda, nullptr, false).energy;
    double e_cur = e_prev;
    for (int inner = 0; inner < opt.max_inner; ++inner) {
      const Eval e0 = evaluate(R, x, eps, lambda, &g, true);
      e_cur = e0.energy;
      // A tiny shift keeps the factorisation defined where the projection zeroed a direction.
      double* hv = R.H.valuePtr();
      double tr = 0.0;
      for (int d : R.diag) tr += hv[d];
      const double shift = 1e-10 * (tr / std::max<double>(1.0, static_cast<double>(R.diag.size()))) + 1e-300;
      for (int d : R.diag) hv[d] += shift;
      if (!ldlt.factorize(R.H)) {
        for (int d : R.diag) hv[d] += 1e-6 * tr / static_cast<double>(R.diag.size());
        if (!ldlt.factorize(R.H)) break;
      }
      step = -ldlt.solve(g);
      ++res.newton_iterations;
      const double dec = -g.dot(step);
      if (!(dec > opt.inner_tolerance * std::abs(e_cur))) break;
      for (std::size_t i = 0; i < m; ++i) x0[i] = x[sz(R.verts[i])];
      double alpha = 1.0;
      bool accepted = false;
      for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
        for (std::size_t i = 0; i < m; ++i)
          x[sz(R.verts[i])] = x0[i] + alpha * Vec2(step(2 * static_cast<Eigen::Index>(i)),
                                                   step(2 * static_cast<Eigen::Index>(i) + 1));
        const double e1 = evaluate(R, x, eps, lambda, nullptr, false).energy;
        if (e1 <= e_cur - 1e-4 * alpha * dec) {
          accepted = true;
          e_cur = e1;
          break;
        }
      }
      if (!accepted) {
        for (std::size_t i = 0; i < m; ++i) x[sz(R.verts[i])] = x0[i];
        break;
      }
      if (budget.out()) break;
    }
    ++res.iterations;
    ev = evaluate(R, x, eps, lambda, nullptr, false);
    out.energy = ev.energy;
    if (opt.should_continue) {
      UntangleProgress p;
      p.outer = res.iterations;
      p.newton = res.newton_iterations;
      p.inverted = static_cast<Index>(invalid_faces(mesh, x).size());
      p.energy = ev.energy;
      p.epsilon = eps;
      p.min_det = ev.min_det;
      p.region_vertices = static_cast<Index>(m);
      if (!opt.should_continue(p)) {
        out.stop = RegionStop::interrupted;
        return out;
      }
    }
    if (budget.out()) {
      out.stop = ev.min_det > 0.0 ? RegionStop::converged : RegionStop::time_limit;
      return out;
    }
    if (ev.min_det > 0.0 && std::abs(e_prev - ev.energy) <= opt.outer_tolerance * std::abs(ev.energy)) {
      out.stop = RegionStop::converged;
      return out;
    }
    // ε update of Garanzha et al. 2021: keep the regularised minimum within reach of the
    // current one while driving ε to 0 as soon as every det J > 0.
    const double sigma = std::max(1.0 - ev.energy / e_prev, 0.1);
    const double mu = (1.0 - sigma) * detail::untangle_chi(ev.min_det, eps);
    eps = ev.min_det < mu ? std::max(opt.epsilon_floor, 2.0 * std::sqrt(mu * (mu - ev.min_det))) : opt.epsilon_floor;
    // Stalled: the count of non-positive triangles no longer falls (with ε at its floor, or for
    // `patience` iterations).
    if (ev.n_bad < best_bad) {
      best_bad = ev.n_bad;
      stalled = 0;
    } else if (ev.n_bad > 0) {
      ++stalled;
      if ((patience > 0 && stalled >= patience) || (eps <= opt.epsilon_floor * 1.000001 && stalled >= 10)) break;
    }
  }
  out.stop = ev.min_det > 0.0 ? RegionStop::converged : RegionStop::not_converged;
  return out;
}

/// Free vertices within `rings` face-rings of the seeds (all free vertices when rings <= 0).
Region make_region(const PolyMesh2& mesh, const VertexFaces& vf, const std::vector<char>& fixed,
                   const std::vector<Index>& seeds, int rings, bool& whole) {
  const Index n = mesh.n_vertices();
  std::vector<char> in(sz(n), 0);
  if (rings <= 0) {
    std::fill(in.begin(), in.end(), 1);
  } else {
    std::vector<Index> front = seeds;
    for (Index v : seeds) in[sz(v)] = 1;
    for (int r = 0; r < rings && !front.empty(); ++r) {
      std::vector<Index> nxt;
      for (Index v : front)
        for (Index fi : vf.of(v)) {
          const Face& f = mesh.faces[sz(fi)];
          for (int k = 0; k < f.size(); ++k)
            if (!in[sz(f[k])]) {
              in[sz(f[k])] = 1;
              nxt.push_back(f[k]);
            }
        }
      front.swap(nxt);
    }
  }
  Region R;
  R.dof.assign(sz(n), -1);
  whole = true;
  for (Index v = 0; v < n; ++v) {
    if (fixed[sz(v)] || vf.of(v).empty()) continue;
    if (!in[sz(v)]) {
      whole = false;
      continue;
    }
    R.dof[sz(v)] = static_cast<Index>(R.verts.size());
    R.verts.push_back(v);
  }
  return R;
}

std::vector<Index> seeds_of(const PolyMesh2& mesh, std::span<const Vec2> x, const std::vector<char>& moved) {
  std::vector<Index> s;
  for (Index fi : invalid_faces(mesh, x)) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k) s.push_back(f[k]);
  }
  for (std::size_t v = 0; v < moved.size(); ++v)
    if (moved[v]) s.push_back(static_cast<Index>(v));
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

bool segments_intersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  const double o1 = orient(p1, p2, q1), o2 = orient(p1, p2, q2);
  const double o3 = orient(q1, q2, p1), o4 = orient(q1, q2, p2);
  if (o1 == 0.0 && o2 == 0.0) {  // collinear: overlap of the projections
    const Vec2 d = p2 - p1;
    double a = (q1 - p1).dot(d), b = (q2 - p1).dot(d);
    if (a > b) std::swap(a, b);
    return b >= 0.0 && a <= d.squaredNorm();
  }
  return ((o1 <= 0.0 && o2 >= 0.0) || (o1 >= 0.0 && o2 <= 0.0)) && ((o3 <= 0.0 && o4 >= 0.0) || (o3 >= 0.0 && o4 <= 0.0));
}

}  // namespace

// ---- public ----------------------------------------------------------------------------------

namespace detail {

double untangle_chi(double det, double eps) {
  const double r = std::sqrt(eps * eps + det * det);
  return det >= 0.0 ? 0.5 * (det + r) : 0.5 * eps * eps / (r - det);
}

double untangle_energy(const Eigen::Matrix2d& J, double eps, double lambda, Eigen::Vector4d* grad,
                       Eigen::Matrix4d* hess) {
  const Eigen::Vector4d v(J(0, 0), J(0, 1), J(1, 0), J(1, 1));
  const double D = v(0) * v(3) - v(1) * v(2);
  const Eigen::Vector4d gD(v(3), -v(2), -v(1), v(0));  // ∇det = vec cof J
  const double r = std::sqrt(eps * eps + D * D);
  const double chi = detail::untangle_chi(D, eps);
  const double chi1 = chi / r;                   // χ'
  const double chi2 = 0.5 * eps * eps / (r * r * r);  // χ''
  const double N = v.squaredNorm() + lambda * (D * D + 1.0);
  const double f = N / chi;
  if (!grad && !hess) return f;
  const Eigen::Vector4d gN = 2.0 * v + 2.0 * lambda * D * gD;
  const Eigen::Vector4d gf = (gN - f * chi1 * gD) / chi;
  if (grad) *grad = gf;
  if (hess) {
    Eigen::Matrix4d HD = Eigen::Matrix4d::Zero();  // ∇²det
    HD(0, 3) = HD(3, 0) = 1.0;
    HD(1, 2) = HD(2, 1) = -1.0;
    const Eigen::Matrix4d HN = 2.0 * Eigen::Matrix4d::Identity() + 2.0 * lambda * (gD * gD.transpose() + D * HD);
    *hess = (HN - chi1 * (gf * gD.transpose() + gD * gf.transpose()) - f * chi2 * gD * gD.transpose() - f * chi1 * HD) /
            chi;
  }
  return f;
}

}  // namespace detail

std::string_view to_string(UntangleStatus s) {
  switch (s) {
    case UntangleStatus::already_valid: return "already-valid";
    case UntangleStatus::untangled: return "untangled";
    case UntangleStatus::boundary_obstruction: return "boundary-obstruction";
    case UntangleStatus::not_converged: return "not-converged";
    case UntangleStatus::interrupted: return "interrupted";
    case UntangleStatus::time_limit: return "time-limit";
  }
  return "?";
}

std::string_view to_string(UntangleReference r) {
  switch (r) {
    case UntangleReference::rest_scaled: return "rest-scaled";
    case UntangleReference::rest: return "rest";
    case UntangleReference::ideal: return "ideal";
  }
  return "?";
}

std::string_view to_string(ObstructionKind k) {
  switch (k) {
    case ObstructionKind::fixed_element_invalid: return "fixed-element-invalid";
    case ObstructionKind::empty_kernel: return "empty-kernel";
    case ObstructionKind::boundary_crossing: return "boundary-crossing";
    case ObstructionKind::nonpositive_area: return "nonpositive-area";
  }
  return "?";
}

std::string_view to_string(UntangleLinearSolver s) {
  switch (s) {
    case UntangleLinearSolver::automatic: return "auto";
    case UntangleLinearSolver::eigen: return "eigen";
    case UntangleLinearSolver::cholmod: return "cholmod";
  }
  return "?";
}

UntangleLinearSolver parse_untangle_linear_solver(std::string_view s) {
  for (UntangleLinearSolver v : {UntangleLinearSolver::automatic, UntangleLinearSolver::eigen, UntangleLinearSolver::cholmod})
    if (to_string(v) == s) return v;
  throw InvalidInputError(fmt::format("unknown untangle linear solver '{}' (expected one of: auto, eigen, cholmod)", s));
}

UntangleReference parse_untangle_reference(std::string_view s) {
  for (UntangleReference r : {UntangleReference::rest_scaled, UntangleReference::rest, UntangleReference::ideal})
    if (to_string(r) == s) return r;
  throw InvalidInputError(fmt::format("unknown untangle reference '{}' (expected one of: rest-scaled, rest, ideal)", s));
}

void check_options(const UntangleOptions& o) {
  auto bad = [](const std::string& what) { throw InvalidInputError("untangle options: " + what); };
  if (!(o.lambda >= 0.0) || !std::isfinite(o.lambda)) bad(fmt::format("lambda must be >= 0 (got {})", o.lambda));
  if (o.max_outer < 0) bad(fmt::format("max_outer must be >= 0 (got {})", o.max_outer));
  if (o.max_inner < 1) bad(fmt::format("max_inner must be >= 1 (got {})", o.max_inner));
  if (o.local_passes < 0) bad(fmt::format("local_passes must be >= 0 (got {})", o.local_passes));
  if (!(o.outer_tolerance >= 0.0)) bad(fmt::format("outer_tolerance must be >= 0 (got {})", o.outer_tolerance));
  if (!(o.inner_tolerance >= 0.0)) bad(fmt::format("inner_tolerance must be >= 0 (got {})", o.inner_tolerance));
  if (!(o.epsilon_floor > 0.0) || !std::isfinite(o.epsilon_floor))
    bad(fmt::format("epsilon_floor must be > 0 (got {})", o.epsilon_floor));
  if (std::isnan(o.max_seconds)) bad("max_seconds is NaN");
}

std::vector<BoundaryObstruction> find_boundary_obstructions(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                            std::span<const Index> fixed_ids) {
  const std::vector<char> fixed = check_and_mask(mesh, x, fixed_ids);
  std::vector<BoundaryObstruction> out;
  const VertexFaces vf = vertex_faces(mesh);

  // 1. A corner (triangle) whose three vertices are fixed and which is not strictly convex.
  for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < n_triples(f); ++k) {
      const Triple t = triple(f, k);
      if (!fixed[sz(t.p)] || !fixed[sz(t.n)] || !fixed[sz(t.q)] || triple_valid(t, x)) continue;
      BoundaryObstruction o{ObstructionKind::fixed_element_invalid, fi, t.p, {}};
      if (f.size() == 3) {
        const double a = signed_area(f, x);
        o.message = fmt::format(
            "triangle {} (vertices {}) has all its vertices fixed and is {} (signed area {:.3g}): no valid mesh "
            "exists with these node positions; redistribute the boundary nodes (or free some of them)",
            fi, face_vertices(f), a < 0.0 ? "inverted" : "degenerate", a);
      } else {
        const double ang = corner_angle_deg(x[sz(t.p)], x[sz(t.n)], x[sz(t.q)]);
        const Index valence = static_cast<Index>(vf.of(t.p).size());
        const std::string angle = ang > 1e-9 ? fmt::format("has an interior angle of {:.1f} degrees (>= 180)", ang)
                                             : std::string("is degenerate (its two edges overlap)");
        o.message = fmt::format(
            "quad {} (vertices {}) cannot be made strictly convex: its corner at fixed vertex {} between fixed "
            "vertices {} and {} {}{}; redistribute the boundary nodes so that this element does not span a "
            "reflex corner, or put a node with at least 2 incident elements at that corner",
            fi, face_vertices(f), t.p, t.n, t.q, angle,
            valence == 1 ? fmt::format(" and vertex {} belongs to this quad only", t.p) : std::string());
      }
      out.push_back(std::move(o));
      break;
    }
  }

  // 2. A free vertex whose star is all fixed and has an empty kernel.
  for (Index v = 0; v < mesh.n_vertices(); ++v) {
    if (fixed[sz(v)] || vf.of(v).empty()) continue;
    bool all_fixed = true;
    for (Index fi : vf.of(v)) {
      const Face& f = mesh.faces[sz(fi)];
      for (int k = 0; k < f.size(); ++k)
        if (f[k] != v && !fixed[sz(f[k])]) all_fixed = false;
    }
    if (!all_fixed || polygon_centroid(star_kernel(mesh, vf, x, v))) continue;
    out.push_back({ObstructionKind::empty_kernel, vf.of(v)[0], v,
                   fmt::format("vertex {} is free, but every other vertex of its {} elements (first: face {}) is fixed "
                               "and no position of vertex {} makes all of them valid (the kernel of its star is "
                               "empty); redistribute the fixed nodes around it or free some of them",
                               v, vf.of(v).size(), vf.of(v)[0], v)});
  }

  // 3. Fixed boundary edges that cross (no injective map can exist).
  const std::vector<BoundaryEdge> be_all = boundary_edges(mesh);
  std::vector<BoundaryEdge> be;
  for (const BoundaryEdge& e : be_all)
    if (fixed[sz(e.a)] && fixed[sz(e.b)]) be.push_back(e);
  if (be.size() >= 2) {
    Vec2 lo = Vec2::Constant(kInf), hi = Vec2::Constant(-kInf);
    double mean_len = 0.0;
    for (const BoundaryEdge& e : be) {
      lo = lo.cwiseMin(x[sz(e.a)]).cwiseMin(x[sz(e.b)]);
      hi = hi.cwiseMax(x[sz(e.a)]).cwiseMax(x[sz(e.b)]);
      mean_len += (x[sz(e.b)] - x[sz(e.a)]).norm();
    }
    mean_len /= static_cast<double>(be.size());
    const Vec2 ext = hi - lo;
    double h = std::max({2.0 * mean_len, ext.maxCoeff() / 2048.0, 1e-300});
    const auto nx = static_cast<std::int64_t>(ext.x() / h) + 1, ny = static_cast<std::int64_t>(ext.y() / h) + 1;
    std::vector<std::pair<std::int64_t, int>> cells;
    for (std::size_t i = 0; i < be.size(); ++i) {
      const Vec2 a = x[sz(be[i].a)], b = x[sz(be[i].b)];
      const auto x0 = std::clamp<std::int64_t>(static_cast<std::int64_t>((std::min(a.x(), b.x()) - lo.x()) / h), 0, nx - 1);
      const auto x1 = std::clamp<std::int64_t>(static_cast<std::int64_t>((std::max(a.x(), b.x()) - lo.x()) / h), 0, nx - 1);
      const auto y0 = std::clamp<std::int64_t>(static_cast<std::int64_t>((std::min(a.y(), b.y()) - lo.y()) / h), 0, ny - 1);
      const auto y1 = std::clamp<std::int64_t>(static_cast<std::int64_t>((std::max(a.y(), b.y()) - lo.y()) / h), 0, ny - 1);
      for (auto cx = x0; cx <= x1; ++cx)
        for (auto cy = y0; cy <= y1; ++cy) cells.emplace_back(cy * nx + cx, static_cast<int>(i));
    }
    std::sort(cells.begin(), cells.end());
    std::vector<std::pair<int, int>> hits;
    for (std::size_t s = 0; s < cells.size();) {
      std::size_t e = s;
      while (e < cells.size() && cells[e].first == cells[s].first) ++e;
      for (std::size_t i = s; i < e; ++i)
        for (std::size_t j = i + 1; j < e; ++j) {
          const BoundaryEdge &A = be[sz(cells[i].second)], &B = be[sz(cells[j].second)];
          if (A.a == B.a || A.a == B.b || A.b == B.a || A.b == B.b) continue;
          if (segments_intersect(x[sz(A.a)], x[sz(A.b)], x[sz(B.a)], x[sz(B.b)]))
            hits.emplace_back(std::min(cells[i].second, cells[j].second), std::max(cells[i].second, cells[j].second));
        }
      s = e;
    }
    std::sort(hits.begin(), hits.end());
    hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
    for (std::size_t h2 = 0; h2 < hits.size() && h2 < 20; ++h2) {
      const BoundaryEdge &A = be[sz(hits[h2].first)], &B = be[sz(hits[h2].second)];
      out.push_back({ObstructionKind::boundary_crossing, A.face, A.a,
                     fmt::format("boundary edge {}-{} (face {}) and boundary edge {}-{} (face {}) cross: the fixed "
                                 "boundary nodes make the outline self-intersecting, so no valid injective mesh "
                                 "exists; fix the target outline or the node distribution along it",
                                 A.a, A.b, A.face, B.a, B.b, B.face)});
    }
  }

  // 4. A component whose boundary is entirely fixed must enclose positive area.
  {
    util::DisjointSets sets(sz(mesh.n_vertices()));
    auto find = [&](Index a) { return static_cast<Index>(sets.find(sz(a))); };
    for (const Face& f : mesh.faces)
      for (int k = 1; k < f.size(); ++k) sets.unite(sz(f[k]), sz(f[0]));
    std::vector<char> comp_free_boundary(sz(mesh.n_vertices()), 0);
    for (const BoundaryEdge& e : be_all)
      if (!fixed[sz(e.a)] || !fixed[sz(e.b)]) comp_free_boundary[sz(find(e.a))] = 1;
    std::vector<double> area(sz(mesh.n_vertices()), 0.0);
    std::vector<Index> first_face(sz(mesh.n_vertices()), -1);
    for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
      const Index c = find(mesh.faces[sz(fi)][0]);
      area[sz(c)] += signed_area(mesh.faces[sz(fi)], x);
      if (first_face[sz(c)] < 0) first_face[sz(c)] = fi;
    }
    for (Index c = 0; c < mesh.n_vertices(); ++c) {
      if (first_face[sz(c)] < 0 || comp_free_boundary[sz(c)] || area[sz(c)] > 0.0) continue;
      out.push_back({ObstructionKind::nonpositive_area, first_face[sz(c)], -1,
                     fmt::format("the component containing face {} has all its boundary nodes fixed, and they "
                                 "enclose an area of {:.3g} (<= 0): the boundary is clockwise or folded over itself; "
                                 "check the orientation of the target outline",
                                 first_face[sz(c)], area[sz(c)])});
    }
  }
  return out;
}

std::optional<std::string> boundary_forces_inversion(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                     std::span<const Index> fixed) {
  const auto obs = find_boundary_obstructions(mesh, x, fixed);
  if (obs.empty()) return std::nullopt;
  if (obs.size() == 1) return obs.front().message;
  return fmt::format("{} (and {} more problem{})", obs.front().message, obs.size() - 1, obs.size() > 2 ? "s" : "");
}

UntangleResult untangle(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> fixed_ids,
                        const UntangleOptions& opt) {
  check_options(opt);
  const std::vector<char> fixed = check_and_mask(mesh, x, fixed_ids);
  const Budget budget{Clock::now(), opt.max_seconds};
  UntangleResult res;
  auto finish = [&](UntangleStatus status, std::string msg) {
    res.status = status;
    res.still_inverted = invalid_faces(mesh, x);
    res.inverted_after = static_cast<Index>(res.still_inverted.size());
    res.success = res.inverted_after == 0 && status != UntangleStatus::boundary_obstruction;
    res.min_quality_after = min_quality(mesh, x);
    res.seconds = util::seconds_since(budget.t0);
    res.message = std::move(msg);
    return res;
  };

  res.inverted_before = static_cast<Index>(invalid_faces(mesh, x).size());
  res.min_quality_before = min_quality(mesh, x);
  if (res.inverted_before == 0) return finish(UntangleStatus::already_valid, "no element is inverted; nothing to do");

  if (opt.check_boundary) {
    res.obstructions = find_boundary_obstructions(mesh, x, fixed_ids);
    if (!res.obstructions.empty())
      return finish(UntangleStatus::boundary_obstruction, *boundary_forces_inversion(mesh, x, fixed_ids));
  }

  const VertexFaces vf = vertex_faces(mesh);
  std::vector<char> moved(sz(mesh.n_vertices()), 0);
  if (opt.local_first) res.local_moves = local_pass(mesh, vf, x, fixed, opt.local_passes, moved);

  std::vector<Vec2> best = x;
  Index best_bad = static_cast<Index>(invalid_faces(mesh, x).size());
  auto summary = [&]() {
    return fmt::format("{} of {} elements were inverted; local pass: {} moves; global pass: {} region(s), {} outer "
                       "and {} Newton iterations",
                       res.inverted_before, mesh.n_faces(), res.local_moves, res.regions, res.iterations,
                       res.newton_iterations);
  };

  if (best_bad == 0) {
    if (opt.global && opt.polish && res.local_moves > 0) {
      bool whole = false;
      Region R = make_region(mesh, vf, fixed, seeds_of(mesh, x, moved), std::max(opt.region_rings, 3), whole);
      build_simplices(mesh, x, R, opt.reference);
      ++res.regions;
      const RegionOutcome o = solve_region(mesh, x, R, opt, budget, res, 0);
      res.energy = o.energy;
      if (!invalid_faces(mesh, x).empty()) x = best;  // cannot happen (barrier); keep the promise anyway
      if (o.stop == RegionStop::interrupted) return finish(UntangleStatus::interrupted, summary() + "; interrupted");
    }
    return finish(UntangleStatus::untangled, summary());
  }
  if (!opt.global)
    return finish(UntangleStatus::not_converged,
                  fmt::format("{}; {} elements are still inverted (first: face {}) and the global pass is disabled",
                              summary(), best_bad, invalid_faces(mesh, x).front()));

  int rings = opt.region_rings;
  UntangleStatus status = UntangleStatus::not_converged;
  std::size_t prev_size = 0;
  std::vector<Index> prev_verts;
  for (;;) {
    bool whole = false;
    std::vector<Index> seeds = seeds_of(mesh, x, moved);
    seeds.insert(seeds.end(), prev_verts.begin(), prev_verts.end());  // regions only grow
    Region R = make_region(mesh, vf, fixed, seeds, rings, whole);
    // Rings reach no further (the rest lies in other components): this region is all there is.
    if (res.regions > 0 && R.verts.size() <= prev_size) whole = true;
    prev_size = R.verts.size();
    prev_verts = R.verts;
    build_simplices(mesh, x, R, opt.reference);
    ++res.regions;
    const RegionOutcome o = solve_region(mesh, x, R, opt, budget, res, whole ? 0 : 5);
    res.energy = o.energy;
    const Index bad = static_cast<Index>(invalid_faces(mesh, x).size());
    if (bad < best_bad || bad == 0) {
      best_bad = bad;
      best = x;
    } else {
      x = best;  // a failed region must not leave things worse for the next, larger one
    }
    if (bad == 0) {
      status = UntangleStatus::untangled;
      break;
    }
    if (o.stop == RegionStop::interrupted) {
      status = UntangleStatus::interrupted;
      break;
    }
    if (o.stop == RegionStop::time_limit || budget.out()) {
      status = UntangleStatus::time_limit;
      break;
    }
    if (whole) break;
    rings = rings <= 0 ? 0 : 2 * rings;
  }
  x = best;
  if (status == UntangleStatus::untangled) return finish(status, summary());
  const std::vector<Index> left = invalid_faces(mesh, x);
  const std::string why = status == UntangleStatus::interrupted ? "interrupted"
                          : status == UntangleStatus::time_limit
                              ? fmt::format("time limit of {} s reached", opt.max_seconds)
                              : "no valid mesh found";
  return finish(status, fmt::format("{}; {}: {} elements are still inverted (first: face {}); the fixed nodes may "
                                    "admit no valid mesh: redistribute the boundary nodes near it or refine there",
                                    summary(), why, left.size(), left.empty() ? -1 : left.front()));
}

}  // namespace rigidsweep

// The global energy of the untangler (docs/UNTANGLE.md): the regularised foldover-free energy of
// Garanzha, Kaporin, Kudryavtseva, Protais, Ray, Sokolov (ACM TOG 40(4), 2021) over the region's
// (corner) triangles, its gradient and its per-element PSD-projected Hessian.
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <rigidsweep/deform/untangle.hpp>

#include "untangle_stages.hpp"
#include "util/index.hpp"

namespace rigidsweep {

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
  const double chi1 = chi / r;                        // χ'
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
    const Eigen::Matrix4d HN =
        2.0 * Eigen::Matrix4d::Identity() + 2.0 * lambda * (gD * gD.transpose() + D * HD);
    *hess = (HN - chi1 * (gf * gD.transpose() + gD * gf.transpose()) - f * chi2 * gD * gD.transpose() -
             f * chi1 * HD) /
            chi;
  }
  return f;
}

}  // namespace detail

namespace untangling {
namespace {

using util::sz;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// G for a reference triangle (r0, r1, r2): J = [x1 - x0, x2 - x0] E⁻¹ with E = [r1 - r0, r2 - r0].
Eigen::Matrix<double, 3, 2> gradient_operator(const Vec2& r0, const Vec2& r1, const Vec2& r2) {
  Eigen::Matrix2d E;
  E.col(0) = r1 - r0;
  E.col(1) = r2 - r0;
  Eigen::Matrix<double, 3, 2> M;
  M << -1, -1, 1, 0, 0, 1;
  return M * E.inverse();
}

/// The faces with at least one optimised vertex, in face order.
std::vector<Index> region_faces(const PolyMesh2& mesh, const Region& R) {
  std::vector<Index> faces;
  for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
    const Face& f = mesh.faces[sz(fi)];
    bool in = false;
    for (int k = 0; k < f.size(); ++k)
      if (R.dof[sz(f[k])] >= 0) in = true;
    if (in) faces.push_back(fi);
  }
  return faces;
}

/// The signed area of the region at x is fixed by its non-optimised vertices: the reference is
/// scaled to it so det J ≈ 1 on average (the area term then does not fight the boundary).
double reference_scale(const PolyMesh2& mesh, std::span<const Vec2> x, const std::vector<Index>& faces,
                       UntangleReference ref) {
  double s = 1.0;
  if (ref != UntangleReference::rest) {
    double ax = 0.0, ar = 0.0;
    for (Index fi : faces) {
      ax += signed_area(mesh.faces[sz(fi)], x);
      ar += std::abs(signed_area(mesh.faces[sz(fi)], mesh.points));
    }
    if (ax > 0.0 && ar > 0.0) s = std::sqrt(ax / ar);
  }
  return s;
}

/// The one simplex of a triangle: its rest shape, or the ideal one when asked or when the rest
/// triangle is a sliver.
void add_triangle_simplex(const PolyMesh2& mesh, const Face& f, double s, double mean_edge,
                          UntangleReference ref, Region& R) {
  const auto& P = mesh.points;
  const Vec2 r0 = s * P[sz(f[0])], r1 = s * P[sz(f[1])], r2 = s * P[sz(f[2])];
  const double area = 0.5 * orient(r0, r1, r2);
  const double l0 = (r1 - r0).norm(), l1 = (r2 - r1).norm(), l2 = (r0 - r2).norm();
  // Aspect ratio lmax (l0 + l1 + l2) / (4√3 A), 1 for the equilateral triangle.
  const double aspect =
      area > 0.0 ? std::max({l0, l1, l2}) * (l0 + l1 + l2) / (4.0 * std::sqrt(3.0) * area) : kInf;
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
}

/// The four corner simplices of a quad (those of three non-optimised vertices left out).
void add_quad_simplices(const PolyMesh2& mesh, const Face& f, double s, double mean_edge,
                        UntangleReference ref, Region& R) {
  const auto& P = mesh.points;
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

}  // namespace

void build_simplices(const PolyMesh2& mesh, std::span<const Vec2> x, Region& R, UntangleReference ref) {
  const std::vector<Index> faces = region_faces(mesh, R);
  const double s = reference_scale(mesh, x, faces, ref);
  R.simplices.clear();
  R.weight_sum = 0.0;
  const auto& P = mesh.points;
  for (Index fi : faces) {
    const Face& f = mesh.faces[sz(fi)];
    double mean_edge = 0.0;
    for (int k = 0; k < f.size(); ++k) mean_edge += (P[sz(f.next(k))] - P[sz(f[k])]).norm();
    mean_edge *= s / f.size();
    if (!(mean_edge > 0.0)) mean_edge = 1.0;
    if (f.size() == 3)
      add_triangle_simplex(mesh, f, s, mean_edge, ref, R);
    else
      add_quad_simplices(mesh, f, s, mean_edge, ref, R);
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
        R.hpos[s][static_cast<std::size_t>(e)] =
            (a >= 0 && b >= 0) ? slot(std::max(a, b), std::min(a, b)) : -1;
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
    Eigen::Vector2d u =
        (std::abs(a - l2) >= std::abs(c - l2)) ? Eigen::Vector2d(a - l2, b) : Eigen::Vector2d(b, c - l2);
    u.normalize();
    B = l1 * u * u.transpose();
  }
  Eigen::Matrix4d D = Eigen::Matrix4d::Zero();
  D.topLeftCorner<2, 2>() = B;
  D(2, 2) = std::max(Hw(2, 2), 0.0);
  D(3, 3) = std::max(Hw(3, 3), 0.0);
  return W * D * W.transpose();
}

Eval evaluate(Region& R, std::span<const Vec2> x, double eps, double lambda, Eigen::VectorXd* grad,
              bool hessian) {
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

}  // namespace untangling
}  // namespace rigidsweep

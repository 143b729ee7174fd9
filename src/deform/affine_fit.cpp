#include <Eigen/LU>
#include <cmath>
#include <rigidsweep/deform/affine_fit.hpp>

namespace rigidsweep {
namespace {
Vec2 mean(std::span<const Vec2> x) {
  Vec2 m = Vec2::Zero();
  for (const Vec2& p : x) m += p;
  return m / static_cast<double>(x.size());
}
}  // namespace

Affine2 fit_similarity(std::span<const Vec2> from, std::span<const Vec2> to) {
  Affine2 f;
  const Vec2 xm = mean(from), ym = mean(to);
  // As complex numbers: α = Σ conj(x̃) ỹ / Σ |x̃|².
  double re = 0, im = 0, nx = 0;
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Vec2 a = from[i] - xm, b = to[i] - ym;
    re += a.dot(b);
    im += cross2(a, b);
    nx += a.squaredNorm();
  }
  if (nx > 0.0) {
    re /= nx;
    im /= nx;
    f.A << re, -im, im, re;
  }
  f.t = ym - f.A * xm;
  return f;
}

Affine2 fit_affine(std::span<const Vec2> from, std::span<const Vec2> to) {
  if (from.size() < 3) return fit_similarity(from, to);
  const Vec2 xm = mean(from), ym = mean(to);
  Eigen::Matrix2d xx = Eigen::Matrix2d::Zero(), yx = Eigen::Matrix2d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Vec2 a = from[i] - xm, b = to[i] - ym;
    xx += a * a.transpose();
    yx += b * a.transpose();
  }
  // Collinear points leave xx (nearly) singular: the affine map is then undetermined.
  const double tr = xx.trace();
  if (!(xx.determinant() > 1e-12 * tr * tr)) return fit_similarity(from, to);
  Affine2 f;
  f.A = yx * xx.inverse();
  f.t = ym - f.A * xm;
  return f;
}

std::vector<Vec2> apply_map(const Affine2& map, std::span<const Vec2> x) {
  std::vector<Vec2> y;
  y.reserve(x.size());
  for (const Vec2& p : x) y.push_back(map(p));
  return y;
}

}  // namespace rigidsweep

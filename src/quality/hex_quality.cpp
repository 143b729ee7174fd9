#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/hex_quality.hpp>

#include "report_builder.hpp"

namespace rigidsweep {
namespace {

using Frame = std::array<Vec3, 3>;  // columns of one of Verdict's matrices A_0..A_8

double det(const Frame& a) {
  return a[0].dot(a[1].cross(a[2]));
}

/// Verdict's A_0..A_7 (edges from each corner to hex_corner_neighbours) and A_8 (principal axes).
std::array<Frame, 9> hex_frames(std::span<const Vec3, 8> p) {
  std::array<Frame, 9> a;
  for (std::size_t c = 0; c < 8; ++c) {
    for (std::size_t j = 0; j < 3; ++j)
      a[c][j] = p[static_cast<std::size_t>(hex_corner_neighbours[c][j])] - p[c];
  }
  a[8][0] = (p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7]);
  a[8][1] = (p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5]);
  a[8][2] = (p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3]);
  return a;
}

double normalized_det(const Frame& a) {
  const double l0 = a[0].squaredNorm();
  const double l1 = a[1].squaredNorm();
  const double l2 = a[2].squaredNorm();
  // Verdict returns DBL_MAX here; 0 keeps a collapsed hex from passing as perfect.
  if (l0 <= metric_tiny || l1 <= metric_tiny || l2 <= metric_tiny) return 0.0;
  return det(a) / std::sqrt(l0 * l1 * l2);
}

std::array<double, 9> samples_of(const std::array<Frame, 9>& a) {
  std::array<double, 9> s;
  for (std::size_t k = 0; k < 9; ++k) s[k] = normalized_det(a[k]);
  return s;
}

int argmin9(const std::array<double, 9>& s) {
  return static_cast<int>(std::min_element(s.begin(), s.end()) - s.begin());
}

ElementMetrics metrics_of(const std::array<Frame, 9>& a, const std::array<double, 9>& sj,
                          std::span<const Vec3, 8> p) {
  ElementMetrics m;
  m.scaled_jacobian = *std::min_element(sj.begin(), sj.end());

  std::array<double, 9> alpha;
  bool degenerate = false;
  for (std::size_t k = 0; k < 9; ++k) {
    alpha[k] = det(a[k]);
    if (alpha[k] <= metric_tiny) degenerate = true;
  }

  m.jacobian = alpha[8] / 64.0;
  for (std::size_t k = 0; k < 8; ++k) m.jacobian = std::min(m.jacobian, alpha[k]);

  // Shape: 3 min alpha^(2/3) / |A|_F^2; condition: max |A|_F |adj A|_F / alpha / 3. Both are
  // monotone in alpha^2 / |A|^6 and |A|^2 |adj A|^2 / alpha^2, so one cbrt and one sqrt suffice.
  if (degenerate) {
    m.shape = 0.0;
    m.condition = metric_max;
  } else {
    double shape_cubed = std::numeric_limits<double>::infinity();  // min alpha^2 / |A|^6
    double cond_squared = 0.0;
    for (std::size_t k = 0; k < 9; ++k) {
      const Frame& f = a[k];
      const double fro2 = f[0].squaredNorm() + f[1].squaredNorm() + f[2].squaredNorm();
      const double adj2 =
          f[0].cross(f[1]).squaredNorm() + f[1].cross(f[2]).squaredNorm() + f[2].cross(f[0]).squaredNorm();
      const double a2 = alpha[k] * alpha[k];
      shape_cubed = std::min(shape_cubed, a2 / (fro2 * fro2 * fro2));
      cond_squared = std::max(cond_squared, fro2 * adj2 / a2);
    }
    m.shape = 3.0 * std::cbrt(shape_cubed);
    const double cond = std::sqrt(cond_squared);
    m.condition = std::min(cond / 3.0, metric_max);
  }

  // Skew: the largest |cos| between two principal axes.
  const Frame& x = a[8];
  const double n0 = x[0].squaredNorm(), n1 = x[1].squaredNorm(), n2 = x[2].squaredNorm();
  if (n0 <= metric_tiny || n1 <= metric_tiny || n2 <= metric_tiny) {
    m.skew = metric_max;
  } else {
    const Vec3 u0 = x[0] / std::sqrt(n0), u1 = x[1] / std::sqrt(n1), u2 = x[2] / std::sqrt(n2);
    m.skew = std::max({std::abs(u0.dot(u1)), std::abs(u0.dot(u2)), std::abs(u1.dot(u2))});
  }

  double lmin = std::numeric_limits<double>::infinity(), lmax = 0.0;
  for (const auto& e : hex_edges) {
    const double l = (p[static_cast<std::size_t>(e[1])] - p[static_cast<std::size_t>(e[0])]).squaredNorm();
    lmin = std::min(lmin, l);
    lmax = std::max(lmax, l);
  }
  m.edge_ratio = lmin <= metric_tiny ? metric_max : std::min(std::sqrt(lmax / lmin), metric_max);
  return m;
}

void check_nodes_finite(std::span<const Vec3> nodes) {
  for (std::size_t v = 0; v < nodes.size(); ++v) {
    if (!nodes[v].allFinite())
      throw InvalidMeshError(fmt::format("Node {} has a non-finite coordinate ({}, {}, {}).", v, nodes[v].x(),
                                         nodes[v].y(), nodes[v].z()),
                             -1, static_cast<std::int64_t>(v));
  }
}

std::array<Vec3, 8> corners_of(std::span<const Vec3> nodes, const Hex& hex, std::size_t h) {
  std::array<Vec3, 8> p;
  for (std::size_t i = 0; i < 8; ++i) {
    const Index v = hex[i];
    if (v < 0 || static_cast<std::size_t>(v) >= nodes.size())
      throw InvalidMeshError(fmt::format("Hex {} refers to node {} (local node {}), but the mesh has "
                                         "{} nodes.",
                                         h, v, i, nodes.size()),
                             static_cast<std::int64_t>(h), v);
    p[i] = nodes[static_cast<std::size_t>(v)];
  }
  return p;
}

/// The next hex's curved Jacobian into the summary (ids in call order); `sum` of the ratios.
void add_curved_to(CurvedSummary& c, double& sum, const CurvedJacobian& j) {
  const double q = j.ratio();
  const auto id = static_cast<Index>(c.ratio.count);
  if (c.ratio.count == 0 || q < c.ratio.min) c.ratio.min = q, c.ratio.argmin = id;
  if (c.ratio.count == 0 || q > c.ratio.max) c.ratio.max = q, c.ratio.argmax = id;
  sum += q;
  ++c.ratio.count;
  if (j.n_nonpositive > 0) {
    ++c.n_nonpositive;
    if (c.nonpositive.size() < 100) c.nonpositive.push_back(id);
  }
}

void finish_curved(CurvedSummary& c, double sum) {
  if (c.ratio.count > 0) c.ratio.mean = sum / static_cast<double>(c.ratio.count);
}

}  // namespace

std::array<double, 9> hex_scaled_jacobian_samples(std::span<const Vec3, 8> p) noexcept {
  return samples_of(hex_frames(p));
}

double hex_scaled_jacobian(std::span<const Vec3, 8> p) noexcept {
  const auto s = hex_scaled_jacobian_samples(p);
  return *std::min_element(s.begin(), s.end());
}

ElementMetrics hex_metrics(std::span<const Vec3, 8> p) noexcept {
  const auto a = hex_frames(p);
  return metrics_of(a, samples_of(a), p);
}

std::array<Vec3, 8> hex_corners(const HexMesh& mesh, Index h) {
  if (h < 0 || h >= mesh.n_hexes())
    throw InvalidMeshError(fmt::format("Hex {} does not exist; the mesh has {} hexes.", h, mesh.n_hexes()),
                           h);
  return corners_of(mesh.nodes, mesh.hexes[static_cast<std::size_t>(h)], static_cast<std::size_t>(h));
}

std::vector<double> hex_scaled_jacobians(std::span<const Vec3> nodes, std::span<const Hex> hexes) {
  check_nodes_finite(nodes);
  std::vector<double> out;
  out.reserve(hexes.size());
  for (std::size_t h = 0; h < hexes.size(); ++h)
    out.push_back(hex_scaled_jacobian(corners_of(nodes, hexes[h], h)));
  return out;
}

std::vector<double> hex_scaled_jacobians(const HexMesh& mesh) {
  return hex_scaled_jacobians(mesh.nodes, mesh.hexes);
}

std::vector<ElementMetrics> hex_metrics(const HexMesh& mesh) {
  check_nodes_finite(mesh.nodes);
  std::vector<ElementMetrics> out;
  out.reserve(mesh.hexes.size());
  for (std::size_t h = 0; h < mesh.hexes.size(); ++h)
    out.push_back(hex_metrics(corners_of(mesh.nodes, mesh.hexes[h], h)));
  return out;
}

QualityReport hex_quality_report(std::span<const Vec3> nodes, std::span<const Hex> hexes,
                                 std::span<const Index> layer, const QualityOptions& options) {
  if (!layer.empty() && layer.size() != hexes.size())
    throw InvalidMeshError(
        fmt::format("The layer list has {} entries for {} hexes.", layer.size(), hexes.size()));
  check_nodes_finite(nodes);
  const bool layered = !layer.empty();
  detail::ReportBuilder builder(options, hexes.size(), layered);
  for (std::size_t h = 0; h < hexes.size(); ++h) {
    const auto p = corners_of(nodes, hexes[h], h);
    const auto a = hex_frames(p);
    const auto sj = samples_of(a);
    builder.add(ElementType::hex, metrics_of(a, sj, p), argmin9(sj), layered ? layer[h] : -1);
  }
  return std::move(builder).finish(
      [&](Index h) {
        Vec3 c = Vec3::Zero();
        for (Index v : hexes[static_cast<std::size_t>(h)]) c += nodes[static_cast<std::size_t>(v)];
        return Vec3(c / 8.0);
      },
      [](Index h) { return static_cast<std::int64_t>(h) + 1; });
}

QualityReport hex_quality_report(const HexMesh& mesh, const QualityOptions& options) {
  QualityReport r = hex_quality_report(mesh.nodes, mesh.hexes, mesh.layer, options);
  if (mesh.nodes_per_hex != 20 && mesh.nodes_per_hex != 27) return r;
  const std::vector<CurvedJacobian> cj = hex2_gauss_jacobians(mesh);
  CurvedSummary& c = r.curved;
  c.nodes_per_hex = mesh.nodes_per_hex;
  double sum = 0.0;
  for (const CurvedJacobian& j : cj) add_curved_to(c, sum, j);
  finish_curved(c, sum);
  return r;
}

struct HexQualityStream::Impl {
  QualityOptions options;  // before the builder, which keeps a reference to it
  detail::ReportBuilder builder;
  bool layered;
  CurvedSummary curved;
  double curved_sum = 0.0;
  Impl(std::size_t n, bool l, const QualityOptions& o) : options(o), builder(options, n, l), layered(l) {}
};

HexQualityStream::HexQualityStream(std::size_t n_hexes, bool layered, const QualityOptions& options)
    : impl_(std::make_unique<Impl>(n_hexes, layered, options)) {}
HexQualityStream::~HexQualityStream() = default;
HexQualityStream::HexQualityStream(HexQualityStream&&) noexcept = default;
HexQualityStream& HexQualityStream::operator=(HexQualityStream&&) noexcept = default;

ElementMetrics HexQualityStream::add(std::span<const Vec3, 8> p, Index layer) {
  const auto a = hex_frames(p);
  const auto sj = samples_of(a);
  const ElementMetrics m = metrics_of(a, sj, p);
  // The centroid as hex_quality_report() sums it: node by node, then / 8.
  impl_->builder.add(ElementType::hex, m, argmin9(sj), impl_->layered ? layer : -1, [&p] {
    Vec3 c = Vec3::Zero();
    for (const Vec3& x : p) c += x;
    return Vec3(c / 8.0);
  });
  return m;
}

void HexQualityStream::add_curved(const CurvedJacobian& j, int nodes_per_hex) {
  impl_->curved.nodes_per_hex = nodes_per_hex;
  add_curved_to(impl_->curved, impl_->curved_sum, j);
}

QualityReport HexQualityStream::finish() {
  QualityReport r = std::move(impl_->builder)
                        .finish([](Index) { return Vec3(Vec3::Zero()); },
                                [](Index h) { return static_cast<std::int64_t>(h) + 1; });
  if (impl_->curved.nodes_per_hex > 8) {
    r.curved = impl_->curved;
    finish_curved(r.curved, impl_->curved_sum);
  }
  return r;
}

}  // namespace rigidsweep

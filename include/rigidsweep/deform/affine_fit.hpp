#pragma once
// Least-squares affine and similarity maps between point sets (Roca & Sarrate: the affine map
// A = (Σ ỹ x̃ᵀ)(Σ x̃ x̃ᵀ)⁻¹, b = ȳ − A x̄ on centred points).
#include <Eigen/Core>
#include <rigidsweep/mesh/types.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

struct Affine2 {
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  Vec2 t = Vec2::Zero();
  Vec2 operator()(const Vec2& x) const { return A * x + t; }
  bool operator==(const Affine2& o) const { return A == o.A && t == o.t; }
};

/// Least-squares similarity (rotation, uniform scale, translation) taking `from` to `to`; a
/// translation for one point. \pre from.size() == to.size() >= 1
Affine2 fit_similarity(std::span<const Vec2> from, std::span<const Vec2> to);

/// Least-squares affine map taking `from` to `to`; falls back to fit_similarity() when the points
/// are fewer than three or (nearly) collinear.
Affine2 fit_affine(std::span<const Vec2> from, std::span<const Vec2> to);

std::vector<Vec2> apply_map(const Affine2& map, std::span<const Vec2> x);

}  // namespace rigidsweep

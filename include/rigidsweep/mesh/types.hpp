#pragma once
#include <Eigen/Core>
#include <cstdint>

namespace rigidsweep {

using Index = std::int32_t;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

/// z-component of the cross product of two planar vectors.
inline double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace rigidsweep

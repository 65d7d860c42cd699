#include "coop/sim/geometry.hpp"

#include <cmath>
#include <limits>

namespace coop::sim {

double time_of_impact(const Eigen::Vector2d& start_m, const Eigen::Vector2d& displacement_m,
                      const Eigen::Vector2d& center_m, double contact_distance_m) {
  constexpr double kNone = 2.0;
  const Eigen::Vector2d p = start_m - center_m;
  const double approach = p.dot(displacement_m);
  if (approach >= 0.0) {
    return kNone;
  }
  const double c = p.squaredNorm() - contact_distance_m * contact_distance_m;
  if (c <= 0.0) {
    // Already touching: only a clearly inward motion is an impact. A tangential slide, whose
    // inward component is round-off, is free.
    const double kTangentTolerance = 1e-9;
    return approach < -kTangentTolerance * std::sqrt(p.squaredNorm() * displacement_m.squaredNorm())
               ? 0.0
               : kNone;
  }
  const double a = displacement_m.squaredNorm();
  const double discriminant = approach * approach - a * c;
  if (discriminant < 0.0) {
    return kNone;
  }
  // Smaller root of a t^2 + 2 approach t + c = 0, in the cancellation-free form c / q.
  const double q = -approach + std::sqrt(discriminant);
  return c / q;
}

double ray_circle_range_m(const Eigen::Vector2d& origin_m, const Eigen::Vector2d& direction,
                          const Circle& circle) {
  const Eigen::Vector2d p = circle.center_m - origin_m;
  const double along = p.dot(direction);
  const double c = p.squaredNorm() - circle.radius_m * circle.radius_m;
  if (along <= 0.0 || c <= 0.0) {
    return std::numeric_limits<double>::infinity();
  }
  const double discriminant = along * along - c;
  if (discriminant < 0.0) {
    return std::numeric_limits<double>::infinity();
  }
  return c / (along + std::sqrt(discriminant));
}

}  // namespace coop::sim

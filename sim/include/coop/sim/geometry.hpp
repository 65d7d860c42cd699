/// @file
/// Planar circle geometry for contacts and laser ray casting.
#pragma once

#include <Eigen/Core>

namespace coop::sim {

/// A disc in the plane (an obstacle cylinder, or a UGV body).
struct Circle {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double radius_m = 0.0;
};

/// Time of impact of a moving point against a static disc of radius contact_distance_m (the sum
/// of the two radii): the smallest t in [0, 1] with |start + t d - center| = contact_distance,
/// while approaching. Returns a value > 1 when there is no impact in the step. A point already
/// at or inside the contact distance and moving inward has impact 0; moving outward it has none.
double time_of_impact(const Eigen::Vector2d& start_m, const Eigen::Vector2d& displacement_m,
                      const Eigen::Vector2d& center_m, double contact_distance_m);

/// Distance along the unit direction from origin to the first crossing of the circle, or
/// +infinity when the ray misses it (or starts inside it).
double ray_circle_range_m(const Eigen::Vector2d& origin_m, const Eigen::Vector2d& direction,
                          const Circle& circle);

}  // namespace coop::sim

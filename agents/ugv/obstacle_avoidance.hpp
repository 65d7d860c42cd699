/// @file
/// Local obstacle avoidance of one UGV from its own laser: the term v_oa,i (W) that the UGV adds
/// on board to the controller's command v_G,i (control.md 8.1, 14.9) and publishes on
/// coop/ugv/oa so that the controller compensates it on the UAV.
///
/// Policies are chosen by name (registry): "radial" is the paper's law (control.md 13) on the
/// closest laser return, "radial_tangential" (the default) adds a tangential term so that a
/// robot driven straight at an obstacle goes around it instead of stalling in front of it, and
/// "none" never avoids. register_oa_policy() adds others.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "ugv_types.hpp"

namespace coop::ugv {

/// Parameters of the repulsive law. Defaults: control.md 13 (rho_0 = 0.15 m, k_rep =
/// 0.004 m^3/s, cap 0.3 m/s, UGV radius 0.065 m).
struct OaParams {
  double robot_radius_m = 0.065;  ///< clearance = distance to the return - this
  double influence_m = 0.15;      ///< rho_0: no repulsion at or beyond this clearance
  double gain_m3_s = 0.004;       ///< k_rep
  double max_speed_m_s = 0.3;     ///< cap of the radial term
  double tangential_gain = 1.0;   ///< radial_tangential: tangential speed per unit of redirected
};

/// Throws std::invalid_argument("OaParams.<field>: ...") for the first bad field.
void validate(const OaParams& params);

/// Radial speed of the paper's law for a clearance rho (m): min(k (1/rho - 1/rho_0)^2, cap) for
/// 0 < rho < rho_0, the cap for rho <= 0, 0 beyond rho_0. C^1 at rho_0.
double repulsion_speed_m_s(const OaParams& params, double clearance_m);

/// The closest obstacle as a policy sees it.
struct ObstacleView {
  bool seen = false;                                   ///< a return within the laser's range
  Eigen::Vector2d offset_m = Eigen::Vector2d::Zero();  ///< body centre -> closest return, W axes
  double clearance_m = 0.0;                            ///< |offset| - robot radius
};

/// A policy's output.
struct OaResult {
  Eigen::Vector2d v_oa_m_s = Eigen::Vector2d::Zero();  ///< W
  double norm_m_s = 0.0;
  bool active = false;          ///< v_oa != 0
  double radial_m_s = 0.0;      ///< magnitude of the radial part
  double tangential_m_s = 0.0;  ///< magnitude of the tangential part
};

/// Interface of an obstacle-avoidance policy. compute() may keep state between calls (e.g. the
/// side chosen to go around an obstacle); reset() forgets it.
class OaPolicy {
 public:
  virtual ~OaPolicy() = default;
  virtual std::string_view name() const = 0;
  /// v_oa for the closest obstacle and the controller's command v_G (W, m/s).
  virtual OaResult compute(const ObstacleView& obstacle, const Eigen::Vector2d& command_m_s) = 0;
  virtual void reset() {}
};

using OaFactory = std::function<std::unique_ptr<OaPolicy>(const OaParams&)>;

/// The policy used when none is named.
inline constexpr const char* kDefaultOaPolicy = "radial_tangential";

/// Names make_oa_policy() knows, built-ins first.
std::vector<std::string> oa_policy_names();
/// Adds a policy; std::invalid_argument if the name is empty or taken.
void register_oa_policy(const std::string& name, OaFactory factory);
/// Builds the named policy (validating the parameters); std::invalid_argument naming the known
/// policies if there is none by that name.
std::unique_ptr<OaPolicy> make_oa_policy(const std::string& name, const OaParams& params);

/// Closest valid return of a scan, in the body frame.
struct ClosestReturn {
  bool found = false;
  double range_m = 0.0;
  double bearing_rad = 0.0;  ///< body frame, counter-clockwise from x
};

/// Validates a scan's layout (finite metadata, 1..max_rays rays, increment > 0 when more than
/// one ray, 0 <= range_min < range_max). Individual rays that are NaN, negative, below
/// range_min or beyond range_max (no return) are skipped, not errors.
InputResult check_scan(const ScanView& scan, std::size_t max_rays);
/// The smallest valid range of a (checked) scan.
ClosestReturn closest_return(const ScanView& scan);

}  // namespace coop::ugv

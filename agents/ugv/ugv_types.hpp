/// @file
/// Plain mirrors of the UGV agent's input messages (idl/sensors.idl, idl/commands.idl) and the
/// verdict on each sample. The header is reduced to its sim-time stamp.
#pragma once

#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

namespace coop::ugv {

/// What happened to an input sample.
enum class InputResult : std::uint8_t {
  kAccepted,
  kOtherRobot,  ///< keyed sample of another robot id: ignored, not an error (shared topics)
  kNonFinite,   ///< NaN or infinite field
  kOutOfRange,  ///< absurd value (e.g. a speed no UGV reaches, a wheel jump, a bad scan layout)
  kOutOfOrder,  ///< not newer than the latest accepted sample of the same input
};

/// Short name of an InputResult, for logs.
const char* to_string(InputResult result);

/// coop::WheelEncoders.
struct EncoderSample {
  double stamp_s = 0.0;
  std::uint32_t robot_id = 0;
  double left_angle_rad = 0.0;  ///< accumulated
  double right_angle_rad = 0.0;
  double left_rate_rad_s = 0.0;
  double right_rate_rad_s = 0.0;
};

/// coop::LaserScan, as a view on the message's ranges (no copy). Body frame, x forward, angles
/// counter-clockwise; a ray without a return reads range_max_m + 1.
struct ScanView {
  double stamp_s = 0.0;
  std::uint32_t robot_id = 0;
  double angle_min_rad = 0.0;
  double angle_increment_rad = 0.0;
  double range_min_m = 0.0;
  double range_max_m = 0.0;
  const float* ranges_m = nullptr;
  std::size_t count = 0;
};

/// coop::UgvVelocityCommand: v_G,i of the feature point, W, without v_oa,i.
struct VelocityCommand {
  double stamp_s = 0.0;
  std::uint32_t robot_id = 0;
  Eigen::Vector2d velocity_m_s = Eigen::Vector2d::Zero();
  double valid_for_s = 0.0;  ///< stale this long after stamp_s; 0 = the driver's timeout
};

}  // namespace coop::ugv

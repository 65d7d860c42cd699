/// @file
/// Plain C++ mirrors of the simulator's output messages (idl/sensors.idl, idl/sim.idl). Field
/// names and units are the IDL's, so the process wrapper translates them one to one. The IDL
/// Header is reduced to `sim_time_s`: wall time, sequence number, sender and origin are the
/// wrapper's (the origin of a sensor sample is the sample itself). Frames: W = world (z up),
/// B = UAV body (FLU), C = camera (optical).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace coop::sim {

/// Bounds of the IDL sequences (idl/common.idl, idl/sim.idl). The library does not limit the
/// team or obstacle count (benchmarks run N = 100); the process wrapper must refuse scenarios
/// above kMaxUgvs UGVs or kMaxObstacles obstacles. Per-message sizes (laser rays, camera points)
/// are validated here.
inline constexpr std::size_t kMaxUgvs = 64;
inline constexpr std::size_t kMaxImagePoints = 96;
inline constexpr std::size_t kMaxLaserRays = 360;
inline constexpr std::size_t kMaxObstacles = 32;

/// coop::Imu (topic coop/uav/imu).
struct Imu {
  double sim_time_s = 0.0;
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();      ///< estimated R_A, B -> W
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();  ///< gyro, B
  Eigen::Vector3d specific_force_m_s2 = Eigen::Vector3d::Zero();     ///< accelerometer, B
};

/// coop::Altimeter (topic coop/uav/altimeter): height of the body origin above the ground.
struct Altimeter {
  double sim_time_s = 0.0;
  double height_m = 0.0;
};

/// coop::VelocitySensor (topic coop/uav/velocity): UAV velocity, W axes.
struct VelocitySensor {
  double sim_time_s = 0.0;
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
};

/// coop::ImagePoint: one anonymous detection, pixels (u = column, v = row).
struct ImagePoint {
  double u_px = 0.0;
  double v_px = 0.0;
};

/// coop::CameraFeatures (topic coop/uav/camera): unordered, anonymous UGV image points.
struct CameraFeatures {
  double sim_time_s = 0.0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  std::uint32_t width_px = 0;
  std::uint32_t height_px = 0;
  std::vector<ImagePoint> points;  ///< at most CameraConfig::max_points (<= kMaxImagePoints)
};

/// coop::WheelEncoders (topic coop/ugv/encoders, keyed by robot_id).
struct WheelEncoders {
  double sim_time_s = 0.0;
  std::uint32_t robot_id = 0;
  double left_angle_rad = 0.0;  ///< accumulated since start
  double right_angle_rad = 0.0;
  double left_rate_rad_s = 0.0;
  double right_rate_rad_s = 0.0;
};

/// coop::LaserScan (topic coop/ugv/scan, keyed by robot_id). Body frame of the UGV (x forward,
/// angles counter-clockwise); a ray without a return reports range_max_m + 1.
struct LaserScan {
  double sim_time_s = 0.0;
  std::uint32_t robot_id = 0;
  float angle_min_rad = 0.0F;
  float angle_increment_rad = 0.0F;
  float range_min_m = 0.0F;
  float range_max_m = 0.0F;
  std::vector<float> ranges_m;  ///< LaserConfig::rays entries (<= kMaxLaserRays)
};

/// coop::UavTruth.
struct UavTruth {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();              ///< p_A, W
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();      ///< R_A, B -> W
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();            ///< W
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();  ///< B
  std::array<double, 4> rotor_speed_rad_s{};  ///< FR, RL, FL, RR (idl/commands.idl order)
};

/// coop::UgvTruth.
struct UgvTruth {
  std::uint32_t robot_id = 0;
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();       ///< feature point, W
  Eigen::Vector2d axle_position_m = Eigen::Vector2d::Zero();  ///< axle midpoint, W
  double heading_rad = 0.0;                                   ///< in (-pi, pi]
  double linear_speed_m_s = 0.0;                              ///< axle midpoint, forward
  double angular_speed_rad_s = 0.0;
  bool in_contact = false;  ///< touching an obstacle or another robot this step
};

/// coop::ObstacleTruth.
struct ObstacleTruth {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double radius_m = 0.0;
};

/// coop::GroundTruth (topic coop/sim/ground_truth). For recording and evaluation only.
struct GroundTruth {
  double sim_time_s = 0.0;
  UavTruth uav;
  std::vector<UgvTruth> ugvs;  ///< configuration order
  std::vector<ObstacleTruth> obstacles;
  std::uint64_t contacts = 0;  ///< times a UGV went from free to in contact, since start
};

}  // namespace coop::sim

/// @file
/// IDL <-> driver translators (the wire format stays at the edge). Field for field; no
/// validation here (the driver validates).
#pragma once

#include "commandsPubSubTypes.h"
#include "driver.hpp"
#include "estimationPubSubTypes.h"
#include "sensorsPubSubTypes.h"
#include "taskPubSubTypes.h"

namespace coop::ugv {

VelocityCommand from_idl(const coop::UgvVelocityCommand& m);
EncoderSample from_idl(const coop::WheelEncoders& m);
/// A view on `m`'s ranges: valid while `m` is.
ScanView from_idl(const coop::LaserScan& m);

/// Wheel speed command of robot `id`, stamped `stamp_s`.
void to_idl(const WheelSpeeds& wheels, std::uint32_t id, double stamp_s,
            coop::WheelSpeedCommand& out);
/// Ideal-kinematics actuation: the feature point's velocity (W), stamped `stamp_s`; valid_for_s
/// 0 lets the simulator apply its own command timeout.
void to_idl(const Eigen::Vector2d& feature_velocity_m_s, std::uint32_t id, double stamp_s,
            coop::UgvVelocityCommand& out);
/// Odometry in the robot's odometry frame, stamped with its encoder sample's time.
void to_idl(const OdometryEstimate& odometry, std::uint32_t id, coop::Odometry& out);
/// The obstacle-avoidance term applied at `stamp_s`.
void to_idl(const DriverOutput& out, std::uint32_t id, double stamp_s,
            coop::ObstacleAvoidance& msg);

}  // namespace coop::ugv

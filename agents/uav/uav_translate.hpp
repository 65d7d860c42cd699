/// @file
/// IDL <-> autopilot translators (the wire format stays at the edge: the autopilot sees only
/// plain structs). Field for field; no validation here (the autopilot validates).
#pragma once

#include "autopilot.hpp"
#include "commandsPubSubTypes.h"
#include "sensorsPubSubTypes.h"

namespace coop::uav {

ImuSample from_idl(const coop::Imu& m);
VelocitySample from_idl(const coop::VelocitySensor& m);
AltimeterSample from_idl(const coop::Altimeter& m);
VelocityCommand from_idl(const coop::UavVelocityCommand& m);

/// Fills the rotor command (order FR, RL, FL, RR) stamped with sim time `stamp_s`.
void to_idl(const RotorSpeeds& speed_rad_s, double stamp_s, coop::RotorSpeedCommand& out);

/// Fills the ideal-kinematics actuation v_A (W) stamped with `stamp_s`; valid_for_s 0 lets the
/// simulator apply its own command timeout.
void to_idl(const Eigen::Vector3d& velocity_m_s, double yaw_rate_rad_s, double stamp_s,
            coop::UavVelocityCommand& out);

}  // namespace coop::uav

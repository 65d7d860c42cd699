/// @file
/// Translators between the IDL types (idl/sensors.idl, idl/estimation.idl) and the localizer's
/// plain structs. Field for field; nothing is validated here (the Localizer does that, so a
/// bad sample is counted as rejected rather than silently repaired).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "estimation.h"
#include "localizer.hpp"
#include "sensors.h"

namespace coop::localizer {

OdometrySample from_idl(const coop::Odometry& in);
AttitudeSample from_idl(const coop::Imu& in);
AltitudeSample from_idl(const coop::Altimeter& in);
VelocitySample from_idl(const coop::VelocitySensor& in);
CameraFrame from_idl(const coop::CameraFeatures& in);

coop::TrackStatus to_idl(TrackStatus status);
/// Fills every field of `out` except the header (the caller sets sim time and origin).
void to_idl(const Estimates& in, coop::RelativeEstimates& out);

/// Parses `count` comma-separated finite numbers; throws std::invalid_argument naming `what`.
std::vector<double> parse_numbers(const std::string& csv, std::size_t count, const char* what);

}  // namespace coop::localizer

#include "translate.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace coop::localizer {

namespace {
std::vector<std::string> split(const std::string& csv) {
  std::vector<std::string> out;
  std::stringstream in(csv);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    out.push_back(b == std::string::npos ? std::string() : item.substr(b, e - b + 1));
  }
  return out;
}

coop::Vector3 to_idl(const Eigen::Vector3d& v) {
  coop::Vector3 out;
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
  return out;
}
}  // namespace

OdometrySample from_idl(const coop::Odometry& in) {
  OdometrySample out;
  out.robot_id = in.robot_id();
  out.time_s = in.header().sim_time_s();
  out.x_m = in.x_m();
  out.y_m = in.y_m();
  out.heading_rad = in.heading_rad();
  out.linear_m_s = in.linear_m_s();
  out.angular_rad_s = in.angular_rad_s();
  return out;
}

AttitudeSample from_idl(const coop::Imu& in) {
  AttitudeSample out;
  out.time_s = in.header().sim_time_s();
  const coop::Quaternion& q = in.attitude();
  out.attitude = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
  const coop::Vector3& w = in.angular_velocity_rad_s();
  out.angular_velocity_rad_s = Eigen::Vector3d(w.x(), w.y(), w.z());
  return out;
}

AltitudeSample from_idl(const coop::Altimeter& in) {
  return {in.header().sim_time_s(), in.height_m()};
}

VelocitySample from_idl(const coop::VelocitySensor& in) {
  const coop::Vector3& v = in.velocity_m_s();
  return {in.header().sim_time_s(), Eigen::Vector3d(v.x(), v.y(), v.z())};
}

CameraFrame from_idl(const coop::CameraFeatures& in) {
  CameraFrame out;
  out.time_s = in.header().sim_time_s();
  out.intrinsics.fx_px = in.fx_px();
  out.intrinsics.fy_px = in.fy_px();
  out.intrinsics.cx_px = in.cx_px();
  out.intrinsics.cy_px = in.cy_px();
  out.intrinsics.width_px = static_cast<double>(in.width_px());
  out.intrinsics.height_px = static_cast<double>(in.height_px());
  out.points_px.reserve(in.points().size());
  for (const coop::ImagePoint& p : in.points()) {
    out.points_px.emplace_back(p.u_px(), p.v_px());
  }
  return out;
}

coop::TrackStatus to_idl(TrackStatus status) {
  switch (status) {
    case TrackStatus::kTentative:
      return coop::TRACK_TENTATIVE;
    case TrackStatus::kTracking:
      return coop::TRACK_TRACKING;
    case TrackStatus::kCoasting:
      return coop::TRACK_COASTING;
    case TrackStatus::kLost:
      return coop::TRACK_LOST;
  }
  return coop::TRACK_LOST;
}

void to_idl(const Estimates& in, coop::RelativeEstimates& out) {
  coop::Quaternion q;
  q.w(in.uav_attitude.w());
  q.x(in.uav_attitude.x());
  q.y(in.uav_attitude.y());
  q.z(in.uav_attitude.z());
  out.uav_attitude(q);
  out.uav_angular_velocity_rad_s(to_idl(in.uav_angular_velocity_rad_s));
  out.uav_height_m(in.uav_height_m);
  out.ugvs().clear();
  for (const UgvEstimate& e : in.ugvs) {
    coop::UgvEstimate u;
    u.robot_id(e.robot_id);
    u.position_c_m(to_idl(e.position_c_m));
    u.heading_rad(e.heading_rad);
    u.heading_valid(e.heading_valid);
    std::array<double, 9> cov{};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        cov[static_cast<std::size_t>(3 * r + c)] = e.covariance_c_m2(r, c);
      }
    }
    u.covariance(cov);
    u.status(to_idl(e.status));
    u.since_update_s(e.since_update_s);
    out.ugvs().push_back(u);
  }
}

std::vector<double> parse_numbers(const std::string& csv, std::size_t count, const char* what) {
  std::vector<double> out;
  for (const std::string& item : split(csv)) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || end == nullptr || *end != '\0' || !std::isfinite(v)) {
      throw std::invalid_argument(std::string(what) + ": '" + item + "' is not a finite number");
    }
    out.push_back(v);
  }
  if (out.size() != count) {
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(count) +
                                " comma-separated numbers, got " + std::to_string(out.size()));
  }
  return out;
}

}  // namespace coop::localizer

#include "scenario.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace coop::localizer::test {

namespace {
constexpr double kPi = 3.14159265358979323846;
// Base clock 600 Hz: IMU every 3 ticks (200 Hz), odometry every 6 (100 Hz), altimeter and
// velocity every 12 (50 Hz), camera every 20 (30 Hz).
constexpr int kTickHz = 600;
constexpr int kImuTicks = 3;
constexpr int kOdometryTicks = 6;
constexpr int kSlowTicks = 12;
constexpr int kCameraTicks = 20;

Eigen::Matrix3d rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).matrix(); }
Eigen::Matrix3d ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).matrix(); }
Eigen::Matrix3d rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).matrix(); }

struct OdometryState {
  double phi = 0.0;                             // odometry frame -> world rotation
  Eigen::Vector2d o = Eigen::Vector2d::Zero();  // integrated, with errors
  Eigen::Vector2d p_prev = Eigen::Vector2d::Zero();
  double scale = 1.0;
  double drift_rate = 0.0;
  double drift = 0.0;
  double heading_prev = 0.0;
};
}  // namespace

ScenarioConfig default_scenario(std::uint64_t seed) {
  ScenarioConfig c;
  c.seed = seed;
  c.ids = {1, 2, 3, 4};
  const Eigen::Vector2d c1(-0.6, 0.0);
  const double r1 = 0.6;
  const double w1 = 0.4;
  const Path p1 = [=](double t) {
    return Eigen::Vector2d(c1 + r1 * Eigen::Vector2d(std::cos(w1 * t), std::sin(w1 * t)));
  };
  // UGV 2 moves back and forth on a line, head-on to UGV 1 at kClosePassTime, 0.15 m outside
  // its circle.
  const double tp = kClosePassTime;
  const Eigen::Vector2d radial(std::cos(w1 * tp), std::sin(w1 * tp));
  const Eigen::Vector2d tangent(-std::sin(w1 * tp), std::cos(w1 * tp));
  const Eigen::Vector2d centre2 = p1(tp) + 0.15 * radial;
  const Path p2 = [=](double t) {
    return Eigen::Vector2d(centre2 - tangent * (1.0 * std::sin(0.3 * (t - tp))));
  };
  const Path p3 = [](double t) {
    return Eigen::Vector2d(1.0 + 0.7 * std::sin(0.3 * t), 0.5 + 0.5 * std::sin(0.45 * t + 0.5));
  };
  // UGV 4 drives out of the field of view (x > ~3 m) around t = 30 s and back.
  const Path p4 = [](double t) {
    const double s = (t - 30.0) / 5.0;
    return Eigen::Vector2d(0.8 + 3.2 * std::exp(-s * s), -1.0 + 0.4 * std::sin(0.3 * t));
  };
  c.paths = {p1, p2, p3, p4};
  return c;
}

Scenario::Scenario(ScenarioConfig config) : config_(std::move(config)), rng_(config_.seed) {}

Scenario::UavPose Scenario::uav(double t) const {
  auto position = [this](double s) {
    return Eigen::Vector3d(config_.uav_drift_m * std::sin(0.21 * s),
                           0.75 * config_.uav_drift_m * std::sin(0.17 * s + 0.5),
                           config_.uav_height_m + 0.2 * std::sin(0.13 * s));
  };
  auto attitude = [this](double s) {
    const double yaw = 0.3 + 0.2 * std::sin(0.05 * s);
    const double roll = config_.uav_tilt_rad * std::sin(0.9 * s);
    const double pitch = 0.8 * config_.uav_tilt_rad * std::sin(0.7 * s + 1.0);
    return Eigen::Matrix3d(rz(yaw) * ry(pitch) * rx(roll));
  };
  constexpr double h = 1e-4;
  UavPose pose;
  pose.p = position(t);
  pose.v = (position(t + h) - position(t - h)) / (2.0 * h);
  pose.R = attitude(t);
  const Eigen::Matrix3d w_hat =
      pose.R.transpose() * (attitude(t + h) - attitude(t - h)) / (2.0 * h);
  pose.w_body = Eigen::Vector3d(w_hat(2, 1), w_hat(0, 2), w_hat(1, 0));
  return pose;
}

double Scenario::true_heading(std::size_t i, double t) {
  constexpr double h = 1e-3;
  const Eigen::Vector2d d = config_.paths[i](t + h) - config_.paths[i](t - h);
  double heading = d.norm() < 1e-9 ? last_heading_[i] : std::atan2(d.y(), d.x());
  if (std::abs(wrap_angle(heading - last_heading_[i])) > 0.5 * kPi) {
    heading = wrap_angle(heading + kPi);
  }
  last_heading_[i] = heading;
  return heading;
}

void Scenario::run(
    Localizer& localizer,
    const std::function<void(const std::optional<Estimates>&, const FrameTruth&)>& on_frame) {
  struct Feed : SensorSink {
    Localizer* loc = nullptr;
    const std::function<void(const std::optional<Estimates>&, const FrameTruth&)>* done = nullptr;
    void attitude(const AttitudeSample& s) override { loc->on_attitude(s); }
    void altitude(const AltitudeSample& s) override { loc->on_altitude(s); }
    void velocity(const VelocitySample& s) override { loc->on_velocity(s); }
    void odometry(const OdometrySample& s) override { loc->on_odometry(s); }
    void camera(const CameraFrame& f, const FrameTruth& truth) override {
      (*done)(loc->on_camera(f), truth);
    }
  } feed;
  feed.loc = &localizer;
  feed.done = &on_frame;
  run(feed);
}

void Scenario::run(SensorSink& sink) {
  const std::size_t n = config_.paths.size();
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::poisson_distribution<int> false_positives(config_.false_positives_per_frame);

  std::vector<OdometryState> odo(n);
  last_heading_.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d d = config_.paths[i](1e-3) - config_.paths[i](-1e-3);
    last_heading_[i] = std::atan2(d.y(), d.x());
  }
  for (std::size_t i = 0; i < n; ++i) {
    OdometryState& s = odo[i];
    s.phi = -kPi + 2.0 * kPi * uniform(rng_);
    const Eigen::Vector2d origin(-2.0 + 4.0 * uniform(rng_), -2.0 + 4.0 * uniform(rng_));
    s.p_prev = config_.paths[i](0.0);
    s.o = rotation_2d(-s.phi) * (s.p_prev - origin);
    s.scale = 1.0 + config_.odometry_scale_sigma * normal(rng_);
    s.drift_rate = config_.odometry_drift_sigma_rad_s * normal(rng_);
    s.heading_prev = true_heading(i, 0.0);
  }

  const Eigen::Matrix3d& R_BC = config_.R_BC;
  const long ticks = static_cast<long>(config_.duration_s * kTickHz);
  const double dt_odo = static_cast<double>(kOdometryTicks) / kTickHz;
  for (long k = 0; k <= ticks; ++k) {
    const double t = static_cast<double>(k) / kTickHz;
    const UavPose pose = uav(t);
    if (k % kImuTicks == 0 && (!config_.imu_enabled || config_.imu_enabled(t))) {
      const Eigen::Vector3d e(normal(rng_), normal(rng_), normal(rng_));
      const Eigen::Vector3d noise = config_.attitude_sigma_rad * e;
      AttitudeSample a;
      a.time_s = t;
      a.attitude = Eigen::Quaterniond(pose.R) *
                   Eigen::Quaterniond(Eigen::AngleAxisd(noise.norm(), noise.normalized()));
      a.attitude.normalize();
      a.angular_velocity_rad_s =
          pose.w_body +
          config_.gyro_sigma_rad_s * Eigen::Vector3d(normal(rng_), normal(rng_), normal(rng_));
      sink.attitude(a);
    }
    if (k % kSlowTicks == 0) {
      sink.altitude({t, pose.p.z() + config_.altimeter_sigma_m * normal(rng_)});
    }
    if (k % kSlowTicks == kSlowTicks / 2 &&
        (!config_.velocity_enabled || config_.velocity_enabled(t))) {
      sink.velocity({t, pose.v + config_.velocity_sigma_m_s *
                                     Eigen::Vector3d(normal(rng_), normal(rng_), normal(rng_))});
    }
    if (k % kOdometryTicks == 0 && k > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        OdometryState& s = odo[i];
        const Eigen::Vector2d p = config_.paths[i](t);
        const double heading = true_heading(i, t);
        s.drift += s.drift_rate * dt_odo +
                   config_.odometry_heading_rw_rad_sqrt_s * std::sqrt(dt_odo) * normal(rng_);
        if (config_.odometry_restart && config_.odometry_restart(config_.ids[i], t)) {
          s.phi = heading;
          s.drift = 0.0;
          s.o = Eigen::Vector2d(0.1, 0.0);
        } else {
          s.o += s.scale * (rotation_2d(-s.phi - s.drift) * (p - s.p_prev));
        }
        s.p_prev = p;
        OdometrySample o;
        o.robot_id = config_.ids[i];
        o.time_s = t;
        o.x_m = s.o.x() + config_.odometry_noise_m * normal(rng_);
        o.y_m = s.o.y() + config_.odometry_noise_m * normal(rng_);
        o.heading_rad = wrap_angle(heading - s.phi - s.drift + 0.002 * normal(rng_));
        o.linear_m_s = (p - config_.paths[i](t - dt_odo))
                           .dot(Eigen::Vector2d(std::cos(heading), std::sin(heading))) /
                       dt_odo;
        o.angular_rad_s = wrap_angle(heading - s.heading_prev) / dt_odo;
        s.heading_prev = heading;
        if (!config_.odometry_enabled || config_.odometry_enabled(o.robot_id, t)) {
          sink.odometry(o);
        }
      }
    }
    if (k % kCameraTicks == 0) {
      const Eigen::Matrix3d R_WC = pose.R * R_BC;
      const Intrinsics& cam = config_.camera;
      CameraFrame frame;
      frame.time_s = t;
      frame.intrinsics = cam;
      FrameTruth truth;
      truth.time_s = t;
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector2d xy = config_.paths[i](t);
        const Eigen::Vector3d r =
            Eigen::Vector3d(xy.x(), xy.y(), 0.0) - (pose.p + pose.R * config_.t_BC_m);
        const Eigen::Vector3d pc = R_WC.transpose() * r;
        truth.position_c_m.push_back(pc);
        truth.position_w_m.push_back(xy);
        truth.heading_w_rad.push_back(true_heading(i, t));
        bool in_view = false;
        if (pc.z() > 0.01) {
          const double u = cam.fx_px * pc.x() / pc.z() + cam.cx_px;
          const double v = cam.fy_px * pc.y() / pc.z() + cam.cy_px;
          in_view = u >= 0.0 && u < cam.width_px && v >= 0.0 && v < cam.height_px;
          if (in_view && uniform(rng_) >= config_.miss_probability) {
            frame.points_px.emplace_back(u + config_.pixel_sigma_px * normal(rng_),
                                         v + config_.pixel_sigma_px * normal(rng_));
          }
        }
        truth.in_view.push_back(in_view);
      }
      truth.false_positives = false_positives(rng_);
      for (int f = 0; f < truth.false_positives; ++f) {
        frame.points_px.emplace_back(cam.width_px * uniform(rng_), cam.height_px * uniform(rng_));
      }
      std::shuffle(frame.points_px.begin(), frame.points_px.end(), rng_);
      sink.camera(frame, truth);
    }
  }
}

}  // namespace coop::localizer::test

#include "localizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "assignment.hpp"

namespace coop::localizer {

const char* to_string(InputResult result) {
  switch (result) {
    case InputResult::kAccepted:
      return "accepted";
    case InputResult::kNonFinite:
      return "non-finite";
    case InputResult::kOutOfRange:
      return "out of range";
    case InputResult::kUnknownId:
      return "unknown robot id";
    case InputResult::kOutOfOrder:
      return "out of order";
    case InputResult::kWrongSize:
      return "wrong size";
  }
  return "?";
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kUnknownPhiVariance = kPi * kPi;
constexpr double kUnknownPositionVariance = 1e6;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Sample buffers (per stream). Odometry at 100 Hz keeps 0.64 s, attitude at 200 Hz 0.32 s,
// velocity at 50 Hz 5 s: enough for a frame that arrives late and for long gaps.
constexpr std::size_t kOdometryBuffer = 64;
constexpr std::size_t kAttitudeBuffer = 64;
constexpr std::size_t kAltitudeBuffer = 32;
constexpr std::size_t kVelocityBuffer = 256;
// Baseline of a candidate's velocity estimate.
constexpr double kVelocityBaselineS = 0.3;
// Odometry is extrapolated at most this far past its last sample.
constexpr double kOdometryExtrapolationMaxS = 0.1;
// Bounds beyond which an input value is absurd.
constexpr double kMaxAbsPositionM = 1e5;
constexpr double kMaxAbsHeadingRad = 1e4;
constexpr double kMaxUgvSpeedM_S = 100.0;
constexpr double kMaxRateRad_S = 100.0;
constexpr double kMaxHeightM = 1e4;
constexpr double kMaxUavSpeedM_S = 200.0;
constexpr double kQuaternionNormTolerance = 1e-3;
constexpr double kMaxPixelDimension = 1e5;
// Odometry stamped this far past the newest UAV sensor sample is refused: accepted, it would
// make every honest sample of that robot out of order.
constexpr double kMaxOdometryLeadS = 1.0;

double sq(double x) { return x * x; }

bool finite(double x) { return std::isfinite(x); }

template <class Derived>
bool finite(const Eigen::MatrixBase<Derived>& m) {
  return m.allFinite();
}

/// Fixed-capacity ring buffer; index 0 is the oldest element. Never allocates after
/// construction.
template <class T>
class Ring {
 public:
  explicit Ring(std::size_t capacity = 1) : data_(std::max<std::size_t>(capacity, 1)) {}
  void push(const T& value) {
    data_[(start_ + size_) % data_.size()] = value;
    if (size_ < data_.size()) {
      ++size_;
    } else {
      start_ = (start_ + 1) % data_.size();
    }
  }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const T& operator[](std::size_t i) const { return data_[(start_ + i) % data_.size()]; }
  const T& back() const { return (*this)[size_ - 1]; }
  void clear() { start_ = size_ = 0; }
  /// Index of the newest element whose time_s is <= t, or -1.
  int latest_at_or_before(double t) const {
    for (std::size_t k = size_; k > 0; --k) {
      if ((*this)[k - 1].time_s <= t) {
        return static_cast<int>(k - 1);
      }
    }
    return -1;
  }

 private:
  std::vector<T> data_;
  std::size_t start_ = 0;
  std::size_t size_ = 0;
};

struct OdoPoint {
  double time_s = 0.0;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double heading_rad = 0.0;
};

/// A UGV's odometry evaluated at a frame's time.
struct OdoEval {
  bool fresh = false;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  double heading_rad = 0.0;
  std::uint32_t epoch = 0;
};

struct AttPoint {
  double time_s = 0.0;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
};

struct AltPoint {
  double time_s = 0.0;
  double height_m = 0.0;
};

/// Velocity sample with the running integral of the velocity (dead-reckoned UAV position).
struct VelPoint {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
};

/// One point associated with a track or candidate: frame index, r (W axes, m), per-axis
/// variance of r (m^2).
struct Obs {
  std::uint64_t frame = 0;
  double time_s = 0.0;
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  double var = 0.0;
};

/// What the identity test needs of a past frame: its time, the camera's dead-reckoned
/// horizontal position c (so q = r + c is fixed in W up to slow drift) and every UGV's odometry.
struct FrameRecord {
  std::uint64_t index = std::numeric_limits<std::uint64_t>::max();
  double time_s = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  std::vector<OdoEval> odo;
};

struct Track {
  std::uint32_t id = 0;
  Ring<OdoPoint> odo{kOdometryBuffer};
  std::uint32_t epoch = 0;  ///< odometry epoch (incremented on a reset)
  OdoEval odo_now;
  OdoEval last_fresh_odo;    ///< at the last frame with fresh odometry
  bool confirmed = false;    ///< identity confirmed (TRACKING / COASTING)
  bool r_valid = false;      ///< the filter holds a position for it
  bool updated = false;      ///< associated with a point in this frame
  int reacquire_hits = 0;    ///< gated hits while LOST with a valid prediction
  int reacquire_misses = 0;  ///< consecutive misses during a re-acquisition
  int coast_frames = 0;
  double last_update_s = kNaN;
  std::uint32_t phi_epoch = 0;  ///< odometry epoch the phi estimate refers to
  Ring<Obs> history;
  int tentative = -1;  ///< candidate hypothesised to be this UGV in this frame
};

struct Candidate {
  bool active = false;
  Ring<Obs> history;
  Eigen::Vector2d q_last = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double t_last = 0.0;
  int hits = 0;
  bool seen = false;
  Eigen::Vector2d r_last = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov_last = Eigen::Matrix2d::Zero();
};

struct Measurement {
  Eigen::Vector2d r = Eigen::Vector2d::Zero();
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  bool assigned = false;
};

struct Pairing {
  bool valid = false;
  double cost = 0.0;
  int dof = 0;
  Registration reg;
  double normalized() const { return dof > 0 ? cost / dof : 0.0; }
};

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument("LocalizerConfig." + field + ": " + why);
}

std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", v);
  return text;
}

void check_range(const std::string& field, double v, double lo, double hi, bool lo_open) {
  if (!std::isfinite(v) || (lo_open ? !(v > lo) : !(v >= lo)) || !(v <= hi)) {
    bad(field, "must be in " + std::string(lo_open ? "(" : "[") + number(lo) + ", " + number(hi) +
                   "], got " + number(v));
  }
}

}  // namespace

void validate(const LocalizerConfig& c) {
  if (c.ugv_ids.empty()) {
    bad("ugv_ids", "must name at least one robot");
  }
  if (c.ugv_ids.size() > 64) {
    bad("ugv_ids", "at most 64 robots (idl kMaxUgvs)");
  }
  if (std::set<std::uint32_t>(c.ugv_ids.begin(), c.ugv_ids.end()).size() != c.ugv_ids.size()) {
    bad("ugv_ids", "ids must be unique");
  }
  if (!c.R_BC.allFinite() ||
      !(c.R_BC.transpose() * c.R_BC).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      !(std::abs(c.R_BC.determinant() - 1.0) < 1e-6)) {
    bad("R_BC", "must be a rotation matrix");
  }
  if (!c.t_BC_m.allFinite() || !(c.t_BC_m.norm() <= 1.0)) {
    bad("t_BC_m", "must be finite and within 1 m of the body origin");
  }
  check_range("feature_height_m", c.feature_height_m, -10.0, 10.0, false);
  check_range("min_depth_m", c.min_depth_m, 0.0, 10.0, true);
  check_range("pixel_sigma_px", c.pixel_sigma_px, 0.0, 100.0, true);
  check_range("attitude_sigma_rad", c.attitude_sigma_rad, 0.0, 0.5, false);
  check_range("altimeter_sigma_m", c.altimeter_sigma_m, 0.0, 10.0, false);
  check_range("uav_velocity_sigma_m_s", c.uav_velocity_sigma_m_s, 0.0, 10.0, true);
  check_range("uav_max_speed_m_s", c.uav_max_speed_m_s, 0.0, 100.0, true);
  check_range("odometry_scale_sigma", c.odometry_scale_sigma, 0.0, 1.0, false);
  check_range("odometry_sigma_m_s", c.odometry_sigma_m_s, 0.0, 10.0, false);
  check_range("heading_drift_sigma_rad_sqrt_s", c.heading_drift_sigma_rad_sqrt_s, 0.0, 1.0, false);
  check_range("ugv_max_speed_m_s", c.ugv_max_speed_m_s, 0.0, 20.0, true);
  check_range("odometry_jump_m", c.odometry_jump_m, 0.0, 100.0, true);
  check_range("gate_chi2", c.gate_chi2, 0.0, 1000.0, true);
  check_range("lost_after_s", c.lost_after_s, 0.0, 60.0, true);
  check_range("prior_max_sigma_m", c.prior_max_sigma_m, 0.0, 10.0, true);
  check_range("reacquire_hits", c.reacquire_hits, 1.0, 100.0, false);
  check_range("identity_window_s", c.identity_window_s, 0.0, 30.0, true);
  check_range("identity_min_window_s", c.identity_min_window_s, 0.0, c.identity_window_s, true);
  check_range("identity_min_samples", c.identity_min_samples, 3.0, 1000.0, false);
  check_range("registration_sigma_m", c.registration_sigma_m, 0.0, 1.0, true);
  check_range("identity_accept", c.identity_accept, 0.0, 100.0, true);
  check_range("identity_margin", c.identity_margin, 0.0, 1e6, true);
  check_range("integrity_reject", c.integrity_reject, c.identity_accept, 1e4, true);
  check_range("phi_known_sigma_rad", c.phi_known_sigma_rad, 0.0, kPi, true);
  check_range("phi_floor_sigma_rad", c.phi_floor_sigma_rad, 0.0, 1.0, false);
  check_range("heading_valid_sigma_rad", c.heading_valid_sigma_rad, 0.0, kPi, true);
  check_range("candidate_gate_m", c.candidate_gate_m, 0.0, 10.0, true);
  check_range("candidate_timeout_s", c.candidate_timeout_s, 0.0, 10.0, true);
  check_range("max_candidates", c.max_candidates, 1.0, 1024.0, false);
  check_range("attitude_timeout_s", c.attitude_timeout_s, 0.0, 60.0, true);
  check_range("altimeter_timeout_s", c.altimeter_timeout_s, 0.0, 60.0, true);
  check_range("velocity_timeout_s", c.velocity_timeout_s, 0.0, 60.0, true);
  check_range("odometry_timeout_s", c.odometry_timeout_s, 0.0, 60.0, true);
  check_range("max_image_points", c.max_image_points, 1.0, 10000.0, false);
  check_range("history_frames", c.history_frames, 8.0, 4096.0, false);
  if (c.identity_min_samples > c.history_frames) {
    bad("identity_min_samples", "must not exceed history_frames");
  }
}

struct Localizer::Impl {
  explicit Impl(LocalizerConfig c) : config(std::move(c)) {
    validate(config);
    const std::size_t n = config.ugv_ids.size();
    const std::size_t hist = static_cast<std::size_t>(config.history_frames);
    tracks.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      tracks[i].id = config.ugv_ids[i];
      tracks[i].history = Ring<Obs>(hist);
    }
    candidates.resize(static_cast<std::size_t>(config.max_candidates));
    for (Candidate& cand : candidates) {
      cand.history = Ring<Obs>(hist);
    }
    frames.resize(hist);
    for (FrameRecord& f : frames) {
      f.odo.resize(n);
    }
    const Eigen::Index dim = static_cast<Eigen::Index>(3 * n);
    x = Eigen::VectorXd::Zero(dim);
    P = Eigen::MatrixXd::Zero(dim, dim);
    for (std::size_t i = 0; i < n; ++i) {
      P(phi_index(i), phi_index(i)) = kUnknownPhiVariance;
    }
    gain_work.resize(dim, 2);
    f_work.resize(n);
    q_work.resize(n);
  }

  // --- state layout: per UGV i, x = (r_x, r_y, phi) at 3 i -----------------------------------
  static Eigen::Index r_index(std::size_t i) { return static_cast<Eigen::Index>(3 * i); }
  static Eigen::Index phi_index(std::size_t i) { return static_cast<Eigen::Index>(3 * i + 2); }
  Eigen::Vector2d r_of(std::size_t i) const { return x.segment<2>(r_index(i)); }
  Eigen::Matrix2d r_cov(std::size_t i) const { return P.block<2, 2>(r_index(i), r_index(i)); }
  double phi_of(std::size_t i) const { return x(phi_index(i)); }
  double phi_var(std::size_t i) const { return P(phi_index(i), phi_index(i)); }
  bool phi_known(std::size_t i) const {
    return phi_var(i) < sq(config.phi_known_sigma_rad) && tracks[i].phi_epoch == tracks[i].epoch;
  }

  void clear_rows(Eigen::Index k, Eigen::Index count) {
    P.middleRows(k, count).setZero();
    P.middleCols(k, count).setZero();
  }
  void set_r(std::size_t i, const Eigen::Vector2d& r, double var) {
    clear_rows(r_index(i), 2);
    x.segment<2>(r_index(i)) = r;
    P(r_index(i), r_index(i)) = var;
    P(r_index(i) + 1, r_index(i) + 1) = var;
    tracks[i].r_valid = true;
  }
  void reset_r(std::size_t i) {
    clear_rows(r_index(i), 2);
    x.segment<2>(r_index(i)).setZero();
    tracks[i].r_valid = false;
  }
  void set_phi(std::size_t i, double phi, double var) {
    clear_rows(phi_index(i), 1);
    x(phi_index(i)) = wrap_angle(phi);
    P(phi_index(i), phi_index(i)) = var;
    tracks[i].phi_epoch = tracks[i].epoch;
  }
  void forget_phi(std::size_t i) { set_phi(i, 0.0, kUnknownPhiVariance); }

  const FrameRecord* frame_record(std::uint64_t index) const {
    const FrameRecord& f = frames[index % frames.size()];
    return f.index == index ? &f : nullptr;
  }

  // --- sample evaluation at a frame's time (causal: samples stamped <= t) ----------------------
  OdoEval eval_odometry(const Track& tr, double t) const {
    OdoEval e;
    e.epoch = tr.epoch;
    const int k = tr.odo.latest_at_or_before(t);
    if (k < 0) {
      return e;
    }
    const OdoPoint& s = tr.odo[static_cast<std::size_t>(k)];
    const double dt = t - s.time_s;
    e.fresh = dt <= config.odometry_timeout_s;
    e.p = s.p;
    e.heading_rad = s.heading_rad;
    if (k > 0 && dt > 0.0) {
      const OdoPoint& prev = tr.odo[static_cast<std::size_t>(k - 1)];
      const double span = s.time_s - prev.time_s;
      if (span > 0.0 && span <= config.odometry_timeout_s) {
        const double h = std::min(dt, kOdometryExtrapolationMaxS);
        e.p += (s.p - prev.p) * (h / span);
        e.heading_rad += wrap_angle(s.heading_rad - prev.heading_rad) * (h / span);
      }
    }
    return e;
  }

  /// Attitude at t: the newest sample <= t rotated on by its gyro rate (or the oldest sample
  /// when the frame predates the buffer). False if none is within the timeout.
  bool eval_attitude(double t, Eigen::Quaterniond& q, Eigen::Vector3d& w) const {
    if (att.empty()) {
      return false;
    }
    const int k = att.latest_at_or_before(t);
    const AttPoint& s = att[k < 0 ? 0 : static_cast<std::size_t>(k)];
    const double dt = t - s.time_s;
    const bool fresh = std::abs(dt) <= config.attitude_timeout_s;
    q = s.q;
    w = s.w;
    const Eigen::Vector3d theta = s.w * dt;
    const double angle = theta.norm();
    if (fresh && angle > 0.0) {
      q = (s.q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, theta / angle))).normalized();
    }
    return fresh;
  }

  /// Height of the body above the ground at t: a 1-D Kalman filter over the altimeter samples
  /// stamped <= t, predicted with the vertical displacement of the velocity sensor, then moved
  /// on to t the same way. False if the newest altimeter sample <= t is older than the timeout.
  bool eval_altitude(double t, double& h) {
    if (alt.empty()) {
      return false;
    }
    for (std::size_t k = 0; k < alt.size(); ++k) {
      const AltPoint& s = alt[k];
      if (s.time_s <= height_time_s) {
        continue;
      }
      if (s.time_s > t) {
        break;
      }
      const double r = sq(config.altimeter_sigma_m);
      if (!height_init) {
        height_m = s.height_m;
        height_var = r;
        height_init = true;
      } else {
        height_m += vertical_displacement(height_time_s, s.time_s, height_var);
        const double total = height_var + r;
        const double gain = total > 0.0 ? height_var / total : 1.0;
        height_m += gain * (s.height_m - height_m);
        height_var *= 1.0 - gain;
      }
      height_time_s = s.time_s;
    }
    if (!height_init) {
      const AltPoint& s = alt[0];
      h = s.height_m;
      return std::abs(t - s.time_s) <= config.altimeter_timeout_s;
    }
    double var = height_var;
    h = height_m + (t > height_time_s ? vertical_displacement(height_time_s, t, var) : 0.0);
    return t - height_time_s <= config.altimeter_timeout_s;
  }

  /// UAV climb from t0 to t1 by the velocity sensor; adds its variance to `var` (a bound from
  /// uav_max_speed_m_s when the sensor is stale).
  double vertical_displacement(double t0, double t1, double& var) const {
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    const double dt = t1 - t0;
    const bool gap = velocity_gap_end_s > t0 && velocity_gap_end_s <= t1;
    if (eval_uav_position(t0, a) && eval_uav_position(t1, b) && !gap) {
      var += sq(config.uav_velocity_sigma_m_s * dt);
      return b.z() - a.z();
    }
    var += sq(config.uav_max_speed_m_s * dt);
    return 0.0;
  }

  /// Dead-reckoned UAV position at t (running integral of the velocity, held constant-velocity
  /// past the newest sample). False if there is no sample <= t within the timeout.
  bool eval_uav_position(double t, Eigen::Vector3d& p) const {
    const int k = vel.latest_at_or_before(t);
    if (k < 0) {
      return false;
    }
    const VelPoint& s = vel[static_cast<std::size_t>(k)];
    p = s.position_m + s.velocity_m_s * (t - s.time_s);
    return t - s.time_s <= config.velocity_timeout_s;
  }

  /// The newest stamp of the UAV's attitude, altitude and velocity samples (+inf before any).
  double newest_uav_sample_s() const {
    double t = -std::numeric_limits<double>::infinity();
    if (!att.empty()) t = std::max(t, att.back().time_s);
    if (!alt.empty()) t = std::max(t, alt.back().time_s);
    if (!vel.empty()) t = std::max(t, vel.back().time_s);
    return std::isfinite(t) ? t : std::numeric_limits<double>::infinity();
  }

  // --- inputs ---------------------------------------------------------------------------------
  InputResult count(RejectCounts& c, InputResult r) {
    switch (r) {
      case InputResult::kAccepted:
        break;
      case InputResult::kNonFinite:
        ++c.non_finite;
        break;
      case InputResult::kOutOfRange:
        ++c.out_of_range;
        break;
      case InputResult::kUnknownId:
        ++c.unknown_id;
        break;
      case InputResult::kOutOfOrder:
        ++c.out_of_order;
        break;
      case InputResult::kWrongSize:
        ++c.wrong_size;
        break;
    }
    return r;
  }

  InputResult on_odometry(const OdometrySample& s) {
    const auto it = std::find(config.ugv_ids.begin(), config.ugv_ids.end(), s.robot_id);
    if (it == config.ugv_ids.end()) {
      return count(counters.odometry, InputResult::kUnknownId);
    }
    if (!finite(s.time_s) || !finite(s.x_m) || !finite(s.y_m) || !finite(s.heading_rad) ||
        !finite(s.linear_m_s) || !finite(s.angular_rad_s)) {
      return count(counters.odometry, InputResult::kNonFinite);
    }
    if (s.time_s < 0.0 || std::abs(s.x_m) > kMaxAbsPositionM ||
        std::abs(s.y_m) > kMaxAbsPositionM || std::abs(s.heading_rad) > kMaxAbsHeadingRad ||
        std::abs(s.linear_m_s) > kMaxUgvSpeedM_S || std::abs(s.angular_rad_s) > kMaxRateRad_S ||
        s.time_s > newest_uav_sample_s() + kMaxOdometryLeadS) {
      return count(counters.odometry, InputResult::kOutOfRange);
    }
    Track& tr = tracks[static_cast<std::size_t>(it - config.ugv_ids.begin())];
    if (!tr.odo.empty() && !(s.time_s > tr.odo.back().time_s)) {
      return count(counters.odometry, InputResult::kOutOfOrder);
    }
    const Eigen::Vector2d p(s.x_m, s.y_m);
    if (!tr.odo.empty()) {
      const OdoPoint& last = tr.odo.back();
      const double allowed =
          config.ugv_max_speed_m_s * (s.time_s - last.time_s) + config.odometry_jump_m;
      if ((p - last.p).norm() > allowed) {
        // The robot's odometry restarted (new odometry frame): phi_i no longer applies.
        tr.odo.clear();
        ++tr.epoch;
        ++counters.odometry_resets;
      }
    }
    tr.odo.push({s.time_s, p, s.heading_rad});
    return InputResult::kAccepted;
  }

  InputResult on_attitude(const AttitudeSample& s) {
    if (!finite(s.time_s) || !finite(s.attitude.coeffs()) || !finite(s.angular_velocity_rad_s)) {
      return count(counters.attitude, InputResult::kNonFinite);
    }
    if (s.time_s < 0.0 || std::abs(s.attitude.norm() - 1.0) > kQuaternionNormTolerance ||
        s.angular_velocity_rad_s.norm() > kMaxRateRad_S) {
      return count(counters.attitude, InputResult::kOutOfRange);
    }
    if (!att.empty() && !(s.time_s > att.back().time_s)) {
      return count(counters.attitude, InputResult::kOutOfOrder);
    }
    att.push({s.time_s, s.attitude.normalized(), s.angular_velocity_rad_s});
    return InputResult::kAccepted;
  }

  InputResult on_altitude(const AltitudeSample& s) {
    if (!finite(s.time_s) || !finite(s.height_m)) {
      return count(counters.altitude, InputResult::kNonFinite);
    }
    if (s.time_s < 0.0 || !(s.height_m > 0.0) || s.height_m > kMaxHeightM) {
      return count(counters.altitude, InputResult::kOutOfRange);
    }
    if (!alt.empty() && !(s.time_s > alt.back().time_s)) {
      return count(counters.altitude, InputResult::kOutOfOrder);
    }
    alt.push({s.time_s, s.height_m});
    return InputResult::kAccepted;
  }

  InputResult on_velocity(const VelocitySample& s) {
    if (!finite(s.time_s) || !finite(s.velocity_m_s)) {
      return count(counters.velocity, InputResult::kNonFinite);
    }
    if (s.time_s < 0.0 || s.velocity_m_s.norm() > kMaxUavSpeedM_S) {
      return count(counters.velocity, InputResult::kOutOfRange);
    }
    if (!vel.empty() && !(s.time_s > vel.back().time_s)) {
      return count(counters.velocity, InputResult::kOutOfOrder);
    }
    VelPoint p{s.time_s, Eigen::Vector3d::Zero(), s.velocity_m_s};
    if (!vel.empty()) {
      const VelPoint& last = vel.back();
      const double dt = s.time_s - last.time_s;
      p.position_m = last.position_m + 0.5 * (last.velocity_m_s + s.velocity_m_s) * dt;
      if (dt > config.velocity_timeout_s) {
        velocity_gap_end_s = s.time_s;
      }
    }
    vel.push(p);
    return InputResult::kAccepted;
  }

  InputResult check_frame(const CameraFrame& f) const {
    const Intrinsics& k = f.intrinsics;
    if (!finite(f.time_s) || !finite(k.fx_px) || !finite(k.fy_px) || !finite(k.cx_px) ||
        !finite(k.cy_px) || !finite(k.width_px) || !finite(k.height_px)) {
      return InputResult::kNonFinite;
    }
    if (f.time_s < 0.0 || !(k.fx_px > 0.0) || !(k.fy_px > 0.0) || k.fx_px > kMaxPixelDimension ||
        k.fy_px > kMaxPixelDimension || !(k.width_px >= 1.0) || !(k.height_px >= 1.0) ||
        k.width_px > kMaxPixelDimension || k.height_px > kMaxPixelDimension ||
        std::abs(k.cx_px) > kMaxPixelDimension || std::abs(k.cy_px) > kMaxPixelDimension) {
      return InputResult::kOutOfRange;
    }
    if (f.points_px.size() > static_cast<std::size_t>(config.max_image_points)) {
      return InputResult::kWrongSize;
    }
    for (const Eigen::Vector2d& pt : f.points_px) {
      if (!pt.allFinite()) {
        return InputResult::kNonFinite;
      }
    }
    for (const Eigen::Vector2d& pt : f.points_px) {
      if (pt.x() < -k.width_px || pt.x() > 2.0 * k.width_px || pt.y() < -k.height_px ||
          pt.y() > 2.0 * k.height_px) {
        return InputResult::kOutOfRange;
      }
    }
    if (have_frame && !(f.time_s > last_frame_s)) {
      return InputResult::kOutOfOrder;
    }
    return InputResult::kAccepted;
  }

  // --- one frame ------------------------------------------------------------------------------
  std::optional<Estimates> on_camera(const CameraFrame& frame, InputResult* result) {
    const InputResult check = count(counters.camera, check_frame(frame));
    if (result != nullptr) {
      *result = check;
    }
    if (check != InputResult::kAccepted) {
      return std::nullopt;
    }
    const double t = frame.time_s;
    if (!have_frame) {
      first_frame_s = t;
    }
    ++counters.frames;

    // UAV state at t.
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Vector3d w = Eigen::Vector3d::Zero();
    const bool att_fresh = eval_attitude(t, q, w);
    if (!att.empty()) {
      uav_q = q;
      uav_w = w;
    }
    double h = 0.0;
    const bool alt_fresh = eval_altitude(t, h);
    if (!alt.empty()) {
      uav_h = h;
    }
    const Eigen::Matrix3d R_WB = uav_q.toRotationMatrix();
    const Eigen::Matrix3d R_WC = R_WB * config.R_BC;
    const Eigen::Vector3d offset_w = R_WB * config.t_BC_m;
    const double depth = uav_h + offset_w.z() - config.feature_height_m;

    // Camera displacement since the previous frame (W, horizontal).
    Eigen::Vector2d dc = Eigen::Vector2d::Zero();
    bool vel_fresh = false;
    Eigen::Vector3d p_now = Eigen::Vector3d::Zero();
    const bool have_now = eval_uav_position(t, p_now);
    if (have_frame) {
      Eigen::Vector3d p_prev = Eigen::Vector3d::Zero();
      const bool have_prev = eval_uav_position(last_frame_s, p_prev);
      const bool gap = velocity_gap_end_s > last_frame_s && velocity_gap_end_s <= t;
      vel_fresh = have_now && have_prev && !gap;
      if (vel_fresh) {
        dc = (p_now - p_prev).head<2>();
      }
      dc += (offset_w - last_offset_w).head<2>();
    } else {
      vel_fresh = have_now;
    }
    last_offset_w = offset_w;

    // Odometry at t; an epoch change invalidates phi.
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      Track& tr = tracks[i];
      tr.odo_now = eval_odometry(tr, t);
      if (tr.phi_epoch != tr.epoch && phi_var(i) < kUnknownPhiVariance) {
        forget_phi(i);
        tr.history.clear();
      }
      tr.updated = false;
      tr.tentative = -1;
    }

    const FrameRecord* prev = have_frame ? frame_record(frame_index - 1) : nullptr;
    if (prev != nullptr) {
      predict(t - last_frame_s, dc, vel_fresh, *prev);
    }
    for (Track& tr : tracks) {
      if (tr.odo_now.fresh) {
        tr.last_fresh_odo = tr.odo_now;
      }
    }
    Eigen::Vector2d c_now = (prev != nullptr ? prev->c : Eigen::Vector2d::Zero()) + dc;
    FrameRecord& rec = frames[frame_index % frames.size()];
    rec.index = frame_index;
    rec.time_s = t;
    rec.c = c_now;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      rec.odo[i] = tracks[i].odo_now;
    }

    // Back-projection.
    Estimates out;
    out.points = static_cast<int>(frame.points_px.size());
    measurements.clear();
    const bool uav_fresh = att_fresh && alt_fresh;
    if (!uav_fresh) {
      ++counters.frames_without_uav_state;
    } else {
      ViewGeometry view;
      view.R_WC = R_WC;
      view.depth_m = depth;
      view.pixel_sigma_px = config.pixel_sigma_px;
      view.attitude_sigma_rad = config.attitude_sigma_rad;
      view.depth_sigma_m = config.altimeter_sigma_m;
      for (const Eigen::Vector2d& pt : frame.points_px) {
        std::optional<GroundPoint> g;
        if (depth >= config.min_depth_m) {
          g = back_project(pt.x(), pt.y(), frame.intrinsics, view);
        }
        if (!g) {
          ++counters.points_unusable;
          continue;
        }
        measurements.push_back({g->r_m.head<2>(), g->covariance_m2, false});
      }
    }
    out.points_used = static_cast<int>(measurements.size());

    const Eigen::Vector2d common_shift = associate_tracks(t);
    if (!vel_fresh) {
      // Without the velocity sensor the UAV displacement came from the camera: the update moved
      // every updated track by about minus that displacement; the point tracks' frame follows.
      c_now -= common_shift;
      rec.c = c_now;
    }
    update_candidates(t, c_now);
    resolve_identities(t, c_now);
    check_integrity(t);
    update_life(t);

    out.points_assigned = 0;
    for (const Measurement& m : measurements) {
      out.points_assigned += m.assigned ? 1 : 0;
    }
    out.time_s = t;
    out.uav_state_fresh = uav_fresh;
    out.velocity_fresh = vel_fresh;
    out.uav_attitude = uav_q;
    out.uav_angular_velocity_rad_s = uav_w;
    out.uav_height_m = uav_h;
    build_output(t, c_now, R_WC, depth, frame.intrinsics, out);

    have_frame = true;
    last_frame_s = t;
    ++frame_index;
    return out;
  }

  /// EKF prediction: r_i += R(phi_i) (o_i(t) - o_i(t_prev)) - (c(t) - c(t_prev)). The UAV term is
  /// common to every UGV, so its noise enters every r_i-r_j block.
  void predict(double dt, const Eigen::Vector2d& dc, bool vel_fresh, const FrameRecord& prev) {
    const std::size_t n = tracks.size();
    for (std::size_t i = 0; i < n; ++i) {
      Track& tr = tracks[i];
      f_work[i].setZero();
      q_work[i] = 0.0;
      // Across an odometry gap the displacement since the last fresh frame is applied when the
      // odometry resumes (the gap itself was predicted with ugv_max_speed_m_s noise).
      const OdoEval& before = prev.odo[i].fresh ? prev.odo[i] : tr.last_fresh_odo;
      const OdoEval& now = tr.odo_now;
      const bool have = before.fresh && now.fresh && before.epoch == now.epoch;
      const Eigen::Vector2d d_o =
          have ? Eigen::Vector2d(now.p - before.p) : Eigen::Vector2d::Zero();
      const bool stale_step = !(prev.odo[i].fresh && now.fresh);
      const bool known = phi_known(i);
      if (tr.r_valid) {
        double q = sq(config.odometry_sigma_m_s * dt);
        if (have && known) {
          const Eigen::Vector2d d = rotation_2d(phi_of(i)) * d_o;
          x.segment<2>(r_index(i)) += d;
          f_work[i] = Eigen::Vector2d(-d.y(), d.x());
          q += sq(config.odometry_scale_sigma * d_o.norm());
        } else if (have) {
          // Direction unknown: the error of a coast of k frames grows like k |d_o|.
          q += d_o.squaredNorm() * (1.0 + 2.0 * tr.coast_frames);
        }
        if (stale_step) {
          q += sq(config.ugv_max_speed_m_s * dt);
        }
        x.segment<2>(r_index(i)) -= dc;
        q_work[i] = q;
      }
    }
    // P <- F P F^T with F = I + sum_i f_i e_phi_i^T on the r_i rows.
    for (std::size_t i = 0; i < n; ++i) {
      if (!f_work[i].isZero()) {
        P.row(r_index(i)) += f_work[i].x() * P.row(phi_index(i));
        P.row(r_index(i) + 1) += f_work[i].y() * P.row(phi_index(i));
      }
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!f_work[i].isZero()) {
        P.col(r_index(i)) += f_work[i].x() * P.col(phi_index(i));
        P.col(r_index(i) + 1) += f_work[i].y() * P.col(phi_index(i));
      }
    }
    const double common =
        sq((vel_fresh ? config.uav_velocity_sigma_m_s : config.uav_max_speed_m_s) * dt);
    for (std::size_t i = 0; i < n; ++i) {
      if (!tracks[i].r_valid) {
        continue;
      }
      P(r_index(i), r_index(i)) += q_work[i];
      P(r_index(i) + 1, r_index(i) + 1) += q_work[i];
      for (std::size_t j = 0; j < n; ++j) {
        if (tracks[j].r_valid) {
          P(r_index(i), r_index(j)) += common;
          P(r_index(i) + 1, r_index(j) + 1) += common;
        }
      }
      if (phi_known(i)) {
        P(phi_index(i), phi_index(i)) += sq(config.heading_drift_sigma_rad_sqrt_s) * dt;
      }
    }
  }

  void ekf_update(std::size_t i, const Eigen::Vector2d& z, const Eigen::Matrix2d& cov) {
    const Eigen::Index k = r_index(i);
    gain_work = P.middleCols<2>(k);
    const Eigen::Matrix2d s = P.block<2, 2>(k, k) + cov;
    const Eigen::Matrix2d s_inv = s.inverse();
    const Eigen::Vector2d innovation = z - x.segment<2>(k);
    x.noalias() += gain_work * (s_inv * innovation);
    P.noalias() -= gain_work * s_inv * gain_work.transpose();
    for (std::size_t j = 0; j < tracks.size(); ++j) {
      x(phi_index(j)) = wrap_angle(x(phi_index(j)));
    }
  }

  /// Global nearest neighbour (Hungarian on Mahalanobis distances, gated) of the points to the
  /// confirmed tracks and to LOST tracks whose prediction is still good (re-acquisition).
  /// Returns the mean change of the updated tracks' positions (zero if none).
  Eigen::Vector2d associate_tracks(double t) {
    rows.clear();
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const Track& tr = tracks[i];
      if (tr.r_valid && (tr.confirmed || tr.odo_now.fresh)) {
        rows.push_back(i);
      }
    }
    if (rows.empty() || measurements.empty()) {
      return Eigen::Vector2d::Zero();
    }
    cost_work.resize(static_cast<Eigen::Index>(rows.size()),
                     static_cast<Eigen::Index>(measurements.size()));
    for (std::size_t a = 0; a < rows.size(); ++a) {
      const Eigen::Vector2d r = r_of(rows[a]);
      const Eigen::Matrix2d pr = r_cov(rows[a]);
      for (std::size_t m = 0; m < measurements.size(); ++m) {
        const Eigen::Vector2d e = measurements[m].r - r;
        const Eigen::Matrix2d s = pr + measurements[m].cov;
        cost_work(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(m)) =
            e.dot(s.ldlt().solve(e));
      }
    }
    const std::vector<int> assignment = solve_assignment(cost_work, config.gate_chi2);
    prior_work = x;
    for (std::size_t a = 0; a < rows.size(); ++a) {
      if (assignment[a] < 0) {
        continue;
      }
      const std::size_t i = rows[a];
      Measurement& m = measurements[static_cast<std::size_t>(assignment[a])];
      ekf_update(i, m.r, m.cov);
      m.assigned = true;
      ++counters.points_assigned;
      Track& tr = tracks[i];
      tr.updated = true;
      tr.last_update_s = t;
      tr.history.push({frame_index, t, m.r, 0.5 * m.cov.trace()});
      if (!tr.confirmed) {
        if (++tr.reacquire_hits >= config.reacquire_hits) {
          tr.confirmed = true;
          tr.reacquire_hits = 0;
          ++counters.reacquisitions;
        }
      }
    }
    P = 0.5 * (P + P.transpose()).eval();
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();
    int updated = 0;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      if (tracks[i].updated) {
        shift += x.segment<2>(r_index(i)) - prior_work.segment<2>(r_index(i));
        ++updated;
      }
    }
    return updated > 0 ? Eigen::Vector2d(shift / updated) : shift;
  }

  /// Anonymous point tracks in the pseudo-world frame q = r + c (nearest neighbour with a
  /// constant-velocity prediction, Hungarian on distance / gate).
  void update_candidates(double t, const Eigen::Vector2d& c_now) {
    free_points.clear();
    for (std::size_t m = 0; m < measurements.size(); ++m) {
      if (!measurements[m].assigned) {
        free_points.push_back(m);
      }
    }
    counters.points_unassigned += free_points.size();
    active.clear();
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      candidates[k].seen = false;
      if (candidates[k].active) {
        active.push_back(k);
      }
    }
    std::vector<int> assignment(active.size(), -1);
    if (!active.empty() && !free_points.empty()) {
      cost_work.resize(static_cast<Eigen::Index>(active.size()),
                       static_cast<Eigen::Index>(free_points.size()));
      for (std::size_t a = 0; a < active.size(); ++a) {
        const Candidate& cand = candidates[active[a]];
        const double age = t - cand.t_last;
        const Eigen::Vector2d predicted = cand.q_last + cand.velocity * age;
        const double gate = config.candidate_gate_m + 0.5 * config.ugv_max_speed_m_s * age;
        for (std::size_t b = 0; b < free_points.size(); ++b) {
          const Eigen::Vector2d q = measurements[free_points[b]].r + c_now;
          cost_work(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) =
              (q - predicted).squaredNorm() / sq(gate);
        }
      }
      assignment = solve_assignment(cost_work, 1.0);
    }
    std::vector<char> taken(free_points.size(), 0);
    for (std::size_t a = 0; a < active.size(); ++a) {
      if (assignment[a] < 0) {
        continue;
      }
      taken[static_cast<std::size_t>(assignment[a])] = 1;
      const Measurement& m = measurements[free_points[static_cast<std::size_t>(assignment[a])]];
      Candidate& cand = candidates[active[a]];
      observe(cand, t, m, m.r + c_now);
      cand.velocity = history_velocity(cand.history, t);
    }
    for (std::size_t b = 0; b < free_points.size(); ++b) {
      if (taken[b]) {
        continue;
      }
      Candidate* slot = nullptr;
      for (Candidate& cand : candidates) {
        if (!cand.active) {
          slot = &cand;
          break;
        }
      }
      if (slot == nullptr) {
        // Full: replace the candidate seen longest ago (but not one seen in this frame).
        for (Candidate& cand : candidates) {
          if (!cand.seen && (slot == nullptr || cand.t_last < slot->t_last)) {
            slot = &cand;
          }
        }
        if (slot == nullptr) {
          continue;
        }
      }
      const Measurement& m = measurements[free_points[b]];
      slot->active = true;
      slot->history.clear();
      slot->velocity.setZero();
      slot->hits = 0;
      observe(*slot, t, m, m.r + c_now);
    }
    for (Candidate& cand : candidates) {
      if (cand.active && t - cand.t_last > config.candidate_timeout_s) {
        cand.active = false;
      }
    }
    // A candidate that lost its point to another one nearby is a duplicate of it: left alone,
    // the two would share the point frame by frame and block each other's identification.
    for (Candidate& loser : candidates) {
      if (!loser.active || loser.seen) {
        continue;
      }
      const Eigen::Vector2d predicted = loser.q_last + loser.velocity * (t - loser.t_last);
      for (const Candidate& winner : candidates) {
        if (winner.active && winner.seen &&
            (winner.q_last - predicted).norm() < config.candidate_gate_m) {
          loser.active = false;
          break;
        }
      }
    }
  }

  /// Velocity of a point track in the pseudo-world frame over the last kVelocityBaselineS (a
  /// one-frame difference of 1 px noise at 30 Hz is a 0.3 m/s error).
  Eigen::Vector2d history_velocity(const Ring<Obs>& history, double t) const {
    if (history.size() < 2) {
      return Eigen::Vector2d::Zero();
    }
    const Obs& last = history.back();
    const FrameRecord* last_rec = frame_record(last.frame);
    for (std::size_t k = 0; k + 1 < history.size(); ++k) {
      const Obs& first = history[k];
      if (first.time_s < t - kVelocityBaselineS) {
        continue;
      }
      const FrameRecord* first_rec = frame_record(first.frame);
      const double span = last.time_s - first.time_s;
      if (first_rec == nullptr || last_rec == nullptr || span < 0.5 * kVelocityBaselineS) {
        return Eigen::Vector2d::Zero();
      }
      return ((last.r + last_rec->c) - (first.r + first_rec->c)) / span;
    }
    return Eigen::Vector2d::Zero();
  }

  void observe(Candidate& cand, double t, const Measurement& m, const Eigen::Vector2d& q) {
    cand.q_last = q;
    cand.t_last = t;
    ++cand.hits;
    cand.seen = true;
    cand.r_last = m.r;
    cand.cov_last = m.cov;
    cand.history.push({frame_index, t, m.r, 0.5 * m.cov.trace()});
  }

  /// Registration samples of an observation history against UGV u's odometry (same odometry
  /// epoch, within the identity window). False if too few or too short.
  bool build_samples(const Ring<Obs>& history, std::size_t u, double t) {
    samples.clear();
    const Track& tr = tracks[u];
    double first = std::numeric_limits<double>::infinity();
    double last = -first;
    for (std::size_t k = 0; k < history.size(); ++k) {
      const Obs& obs = history[k];
      if (obs.time_s < t - config.identity_window_s) {
        continue;
      }
      const FrameRecord* rec = frame_record(obs.frame);
      if (rec == nullptr) {
        continue;
      }
      const OdoEval& od = rec->odo[u];
      if (!od.fresh || od.epoch != tr.epoch) {
        continue;
      }
      samples.push_back({obs.r + rec->c, od.p, 1.0 / (obs.var + sq(config.registration_sigma_m))});
      first = std::min(first, obs.time_s);
      last = std::max(last, obs.time_s);
    }
    return static_cast<int>(samples.size()) >= config.identity_min_samples &&
           last - first >= config.identity_min_window_s - 1e-9;
  }

  std::optional<AnglePrior> angle_prior(std::size_t u) const {
    if (!phi_known(u)) {
      return std::nullopt;
    }
    return AnglePrior{phi_of(u), phi_var(u)};
  }

  /// Position of UGV u now according to a registration: R(phi) o_u(t) + t - c.
  Eigen::Vector2d fitted_r(const Registration& reg, std::size_t u, const Eigen::Vector2d& c) const {
    return rotation_2d(reg.angle_rad) * tracks[u].odo_now.p + reg.translation_m - c;
  }

  double fitted_var(const Registration& reg, std::size_t u) const {
    const double lever2 = (tracks[u].odo_now.p - reg.o_mean_m).squaredNorm();
    return 4.0 / std::max(reg.weight_sum, 1e-12) + sq(config.registration_sigma_m) +
           lever2 * std::min(reg.angle_variance_rad2, kUnknownPhiVariance);
  }

  /// Identity by motion consistency: every eligible candidate is registered against every
  /// unidentified UGV's odometry; a pairing is confirmed when it is consistent and every
  /// alternative (same candidate with another UGV, same UGV with another candidate) is worse by
  /// identity_margin (chi^2, normalised to the same dof).
  void resolve_identities(double t, const Eigen::Vector2d& c_now) {
    ugvs_open.clear();
    for (std::size_t u = 0; u < tracks.size(); ++u) {
      const Track& tr = tracks[u];
      if (!tr.confirmed && tr.reacquire_hits == 0 && tr.odo_now.fresh) {
        ugvs_open.push_back(u);
      }
    }
    eligible.clear();
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      const Candidate& cand = candidates[k];
      if (cand.active && cand.hits >= config.identity_min_samples) {
        eligible.push_back(k);
      }
    }
    if (ugvs_open.empty() || eligible.empty()) {
      return;
    }
    const std::size_t ne = eligible.size();
    const std::size_t nu = ugvs_open.size();
    pairings.assign(ne * nu, Pairing{});
    for (std::size_t a = 0; a < ne; ++a) {
      for (std::size_t b = 0; b < nu; ++b) {
        const std::size_t u = ugvs_open[b];
        if (!build_samples(candidates[eligible[a]].history, u, t)) {
          continue;
        }
        Pairing& p = pairings[a * nu + b];
        p.reg = register_trajectory(samples, angle_prior(u));
        p.cost = p.reg.cost;
        p.dof = p.reg.dof;
        if (tracks[u].r_valid) {
          const Eigen::Vector2d e = fitted_r(p.reg, u, c_now) - r_of(u);
          const Eigen::Matrix2d s = r_cov(u) + fitted_var(p.reg, u) * Eigen::Matrix2d::Identity();
          // Capped: a wrong prediction costs no more than a point at the gate, so motion
          // evidence can always overrule it.
          p.cost += std::min(e.dot(s.ldlt().solve(e)), config.gate_chi2);
          p.dof += 2;
        }
        p.valid = p.dof > 0;
      }
    }
    auto worse_by_margin = [&](const Pairing& alt, const Pairing& best) {
      if (!alt.valid) {
        return false;
      }
      return alt.cost - best.cost * alt.dof / best.dof > config.identity_margin;
    };
    confirmations.clear();
    for (std::size_t a = 0; a < ne; ++a) {
      for (std::size_t b = 0; b < nu; ++b) {
        const Pairing& p = pairings[a * nu + b];
        if (!p.valid || !(p.normalized() < config.identity_accept)) {
          continue;
        }
        bool unique = true;
        for (std::size_t b2 = 0; b2 < nu && unique; ++b2) {
          if (b2 != b) {
            unique = worse_by_margin(pairings[a * nu + b2], p);
          }
        }
        for (std::size_t a2 = 0; a2 < ne && unique; ++a2) {
          if (a2 != a) {
            // Another candidate that cannot be registered against u yet does not block.
            const Pairing& alt = pairings[a2 * nu + b];
            unique = !alt.valid || worse_by_margin(alt, p);
          }
        }
        if (unique) {
          confirmations.emplace_back(a, b);
        }
      }
    }
    for (const auto& [a, b] : confirmations) {
      const std::size_t u = ugvs_open[b];
      Candidate& cand = candidates[eligible[a]];
      const Pairing& p = pairings[a * nu + b];
      Track& tr = tracks[u];
      set_r(u, fitted_r(p.reg, u, c_now), fitted_var(p.reg, u));
      const double phi_var_fit =
          std::max(p.reg.angle_variance_rad2, sq(config.phi_floor_sigma_rad));
      if (phi_var_fit < sq(config.phi_known_sigma_rad)) {
        set_phi(u, p.reg.angle_rad, phi_var_fit);
      } else if (!phi_known(u)) {
        forget_phi(u);
      }
      tr.confirmed = true;
      tr.reacquire_hits = 0;
      tr.updated = cand.seen;
      tr.last_update_s = cand.t_last;
      tr.coast_frames = 0;
      tr.history = cand.history;
      cand.active = false;
      ++counters.identity_confirmations;
    }
    // Tentative hypotheses for the rest: best consistent joint assignment.
    cost_work.resize(static_cast<Eigen::Index>(nu), static_cast<Eigen::Index>(ne));
    for (std::size_t b = 0; b < nu; ++b) {
      for (std::size_t a = 0; a < ne; ++a) {
        const Pairing& p = pairings[a * nu + b];
        const bool open = !tracks[ugvs_open[b]].confirmed && candidates[eligible[a]].active;
        cost_work(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(a)) =
            open && p.valid ? p.normalized() : std::numeric_limits<double>::infinity();
      }
    }
    const std::vector<int> hyp = solve_assignment(cost_work, config.identity_accept);
    for (std::size_t b = 0; b < nu; ++b) {
      if (hyp[b] >= 0) {
        tracks[ugvs_open[b]].tentative =
            static_cast<int>(eligible[static_cast<std::size_t>(hyp[b])]);
      }
    }
  }

  /// Confirmed tracks: re-check the recent history against the UGV's own odometry (drop the
  /// identity when it no longer fits: a swap or a hijack) and find phi_i when still unknown.
  void check_integrity(double t) {
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      Track& tr = tracks[i];
      if (!tr.confirmed || !tr.odo_now.fresh || !build_samples(tr.history, i, t)) {
        continue;
      }
      const std::optional<AnglePrior> prior = angle_prior(i);
      const Registration reg = register_trajectory(samples, prior);
      if (reg.normalized_cost() > config.integrity_reject) {
        tr.confirmed = false;
        tr.reacquire_hits = 0;
        tr.history.clear();
        reset_r(i);
        ++counters.identity_drops;
        continue;
      }
      const double var = std::max(reg.angle_variance_rad2, sq(config.phi_floor_sigma_rad));
      if (!prior && var < sq(config.phi_known_sigma_rad) &&
          reg.normalized_cost() < config.identity_accept) {
        set_phi(i, reg.angle_rad, var);
        ++counters.phi_bootstraps;
      }
    }
  }

  void update_life(double t) {
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      Track& tr = tracks[i];
      tr.coast_frames = tr.updated ? 0 : tr.coast_frames + 1;
      if (tr.updated) {
        tr.reacquire_misses = 0;
      } else if (tr.reacquire_hits > 0 && ++tr.reacquire_misses >= 2) {
        // A re-acquisition interrupted twice in a row probably started on a wrong point (a
        // false positive in the wide gate) that is now in the filter: forget the position; the
        // identity test finds the UGV again from its motion.
        tr.reacquire_hits = 0;
        tr.reacquire_misses = 0;
        reset_r(i);
      }
      if (tr.confirmed && !tr.updated && t - tr.last_update_s > config.lost_after_s) {
        tr.confirmed = false;
        tr.history.clear();
        ++counters.tracks_lost;
      }
      if (!tr.confirmed && tr.r_valid) {
        const double var = std::max(P(r_index(i), r_index(i)), P(r_index(i) + 1, r_index(i) + 1));
        if (var > sq(config.prior_max_sigma_m)) {
          reset_r(i);
        }
      }
    }
  }

  void build_output(double t, const Eigen::Vector2d& c_now, const Eigen::Matrix3d& R_WC,
                    double depth, const Intrinsics& intrinsics, Estimates& out) const {
    out.ugvs.resize(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const Track& tr = tracks[i];
      UgvEstimate& e = out.ugvs[i];
      e.robot_id = tr.id;
      e.odometry_fresh = tr.odo_now.fresh;
      Eigen::Vector2d r_xy = Eigen::Vector2d::Zero();
      Eigen::Matrix2d cov_xy = Eigen::Matrix2d::Identity() * kUnknownPositionVariance;
      bool known = false;
      double last = kNaN;
      if (tr.r_valid && (tr.confirmed || tr.reacquire_hits > 0 || tr.tentative < 0)) {
        r_xy = r_of(i);
        cov_xy = r_cov(i);
        known = true;
        last = tr.last_update_s;
        e.status = tr.confirmed
                       ? (tr.updated ? TrackStatus::kTracking : TrackStatus::kCoasting)
                       : (tr.reacquire_hits > 0 ? TrackStatus::kTentative : TrackStatus::kLost);
      } else if (tr.tentative >= 0) {
        const Candidate& cand = candidates[static_cast<std::size_t>(tr.tentative)];
        r_xy = cand.seen ? cand.r_last
                         : Eigen::Vector2d(cand.q_last + cand.velocity * (t - cand.t_last) - c_now);
        cov_xy = cand.cov_last + sq(config.registration_sigma_m) * Eigen::Matrix2d::Identity();
        known = true;
        last = cand.t_last;
        e.status = TrackStatus::kTentative;
      } else {
        e.status = TrackStatus::kLost;
        last = tr.last_update_s;
      }
      if (known) {
        const Eigen::Vector3d r(r_xy.x(), r_xy.y(), -depth);
        Eigen::Matrix3d cov_w = Eigen::Matrix3d::Zero();
        cov_w.topLeftCorner<2, 2>() = cov_xy;
        cov_w(2, 2) = height_init ? height_var : sq(config.altimeter_sigma_m);
        e.position_c_m = R_WC.transpose() * r;
        // The (time-filtered) world-axes estimate is rotated into C by this frame's attitude,
        // whose error moves the point by dtheta x P_C.
        const Eigen::Vector3d& pc = e.position_c_m;
        Eigen::Matrix3d skew;
        skew << 0.0, -pc.z(), pc.y(), pc.z(), 0.0, -pc.x(), -pc.y(), pc.x(), 0.0;
        e.covariance_c_m2 = R_WC.transpose() * cov_w * R_WC +
                            sq(config.attitude_sigma_rad) * skew * skew.transpose();
        const std::optional<Eigen::Vector2d> px = project(r, intrinsics, R_WC);
        e.in_view = px && px->x() >= 0.0 && px->x() < intrinsics.width_px && px->y() >= 0.0 &&
                    px->y() < intrinsics.height_px;
      } else {
        e.position_c_m.setZero();
        e.covariance_c_m2 = Eigen::Matrix3d::Identity() * kUnknownPositionVariance;
        e.in_view = false;
      }
      e.since_update_s = std::isnan(last) ? t - first_frame_s : t - last;
      e.heading_valid = false;
      e.heading_rad = 0.0;
      if (phi_known(i) && tr.odo_now.fresh) {
        e.heading_rad = wrap_angle(tr.odo_now.heading_rad + phi_of(i));
        e.heading_valid = std::sqrt(phi_var(i)) < config.heading_valid_sigma_rad;
      }
    }
  }

  const LocalizerConfig config;
  Counters counters;

  std::vector<Track> tracks;
  std::vector<Candidate> candidates;
  std::vector<FrameRecord> frames;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;

  Ring<AttPoint> att{kAttitudeBuffer};
  Ring<AltPoint> alt{kAltitudeBuffer};
  bool height_init = false;
  double height_m = 0.0;
  double height_var = 0.0;
  double height_time_s = -std::numeric_limits<double>::infinity();
  Ring<VelPoint> vel{kVelocityBuffer};
  double velocity_gap_end_s = -std::numeric_limits<double>::infinity();

  bool have_frame = false;
  double last_frame_s = 0.0;
  double first_frame_s = 0.0;
  std::uint64_t frame_index = 0;
  Eigen::Vector3d last_offset_w = Eigen::Vector3d::Zero();
  Eigen::Quaterniond uav_q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d uav_w = Eigen::Vector3d::Zero();
  double uav_h = 0.0;

  // Per-frame workspaces (reused; they grow to the largest frame and stay).
  std::vector<Measurement> measurements;
  std::vector<std::size_t> rows;
  std::vector<std::size_t> free_points;
  std::vector<std::size_t> active;
  std::vector<std::size_t> ugvs_open;
  std::vector<std::size_t> eligible;
  std::vector<Pairing> pairings;
  std::vector<std::pair<std::size_t, std::size_t>> confirmations;
  std::vector<RegistrationSample> samples;
  Eigen::MatrixXd cost_work;
  Eigen::VectorXd prior_work;
  Eigen::Matrix<double, Eigen::Dynamic, 2> gain_work;
  std::vector<Eigen::Vector2d> f_work;
  std::vector<double> q_work;
};

Localizer::Localizer(LocalizerConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}
Localizer::~Localizer() = default;
Localizer::Localizer(Localizer&&) noexcept = default;
Localizer& Localizer::operator=(Localizer&&) noexcept = default;

InputResult Localizer::on_odometry(const OdometrySample& sample) {
  return impl_->on_odometry(sample);
}
InputResult Localizer::on_attitude(const AttitudeSample& sample) {
  return impl_->on_attitude(sample);
}
InputResult Localizer::on_altitude(const AltitudeSample& sample) {
  return impl_->on_altitude(sample);
}
InputResult Localizer::on_velocity(const VelocitySample& sample) {
  return impl_->on_velocity(sample);
}
std::optional<Estimates> Localizer::on_camera(const CameraFrame& frame, InputResult* result) {
  return impl_->on_camera(frame, result);
}
bool Localizer::seed(std::uint32_t id, const Eigen::Vector2d& r_world_m, double sigma_m,
                     std::optional<double> odometry_rotation_rad) {
  Impl& m = *impl_;
  if (!r_world_m.allFinite() || !std::isfinite(sigma_m) || sigma_m <= 0.0 ||
      sigma_m >= m.config.prior_max_sigma_m ||
      (odometry_rotation_rad && !std::isfinite(*odometry_rotation_rad))) {
    return false;
  }
  for (std::size_t i = 0; i < m.tracks.size(); ++i) {
    if (m.tracks[i].id == id) {
      m.set_r(i, r_world_m, sigma_m * sigma_m);
      if (odometry_rotation_rad) {
        m.set_phi(i, *odometry_rotation_rad, 1e-4);
      }
      return true;
    }
  }
  return false;
}

const LocalizerConfig& Localizer::config() const { return impl_->config; }
const Counters& Localizer::counters() const { return impl_->counters; }

}  // namespace coop::localizer

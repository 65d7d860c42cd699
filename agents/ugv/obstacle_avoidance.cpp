#include "obstacle_avoidance.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace coop::ugv {
namespace {

/// Below this speed a command has no tangential component worth following, m/s.
constexpr double kSideEpsilonM_S = 1e-4;

void check(bool ok, const char* field, const char* rule, double v) {
  if (!ok) {
    std::ostringstream s;
    s << "OaParams." << field << ": " << rule << " (got " << v << ")";
    throw std::invalid_argument(s.str());
  }
}

/// Radial part: away from the closest return.
OaResult radial(const OaParams& params, const ObstacleView& obstacle) {
  OaResult r;
  if (!obstacle.seen) {
    return r;
  }
  r.radial_m_s = repulsion_speed_m_s(params, obstacle.clearance_m);
  const double distance = obstacle.offset_m.norm();
  if (r.radial_m_s > 0.0 && distance > 0.0) {
    r.v_oa_m_s = -r.radial_m_s * obstacle.offset_m / distance;
  }
  return r;
}

void finish(OaResult& r) {
  r.norm_m_s = r.v_oa_m_s.norm();
  r.active = r.norm_m_s > 0.0;
}

class NoAvoidance final : public OaPolicy {
 public:
  std::string_view name() const override { return "none"; }
  OaResult compute(const ObstacleView&, const Eigen::Vector2d&) override { return {}; }
};

/// The paper's law (control.md 13) on the closest return.
class RadialPolicy final : public OaPolicy {
 public:
  explicit RadialPolicy(const OaParams& params) : params_(params) {}
  std::string_view name() const override { return "radial"; }
  OaResult compute(const ObstacleView& obstacle, const Eigen::Vector2d&) override {
    OaResult r = radial(params_, obstacle);
    finish(r);
    return r;
  }

 private:
  OaParams params_;
};

/// Radial law plus a tangential term: the part of the command that drives into the obstacle,
/// up to the radial speed, is redirected along the obstacle (times tangential_gain). The side
/// follows the command's own tangential component when the term starts, counter-clockwise for a
/// head-on approach, and is kept until the term vanishes (no chattering). Without an inward
/// command component the law is the radial one.
class RadialTangentialPolicy final : public OaPolicy {
 public:
  explicit RadialTangentialPolicy(const OaParams& params) : params_(params) {}
  std::string_view name() const override { return "radial_tangential"; }
  OaResult compute(const ObstacleView& obstacle, const Eigen::Vector2d& command_m_s) override {
    OaResult r = radial(params_, obstacle);
    const double distance = obstacle.offset_m.norm();
    if (r.radial_m_s <= 0.0 || distance <= 0.0) {
      side_ = 0.0;
      finish(r);
      return r;
    }
    const Eigen::Vector2d away = -obstacle.offset_m / distance;
    const Eigen::Vector2d ccw(-away.y(), away.x());
    const double inward_m_s = std::max(0.0, -command_m_s.dot(away));
    if (side_ == 0.0) {
      const double along = command_m_s.dot(ccw);
      side_ = std::abs(along) > kSideEpsilonM_S ? std::copysign(1.0, along) : 1.0;
    }
    r.tangential_m_s = params_.tangential_gain * std::min(r.radial_m_s, inward_m_s);
    r.v_oa_m_s += side_ * r.tangential_m_s * ccw;
    finish(r);
    return r;
  }
  void reset() override { side_ = 0.0; }

 private:
  OaParams params_;
  double side_ = 0.0;  ///< +1 counter-clockwise, -1 clockwise, 0 not chosen
};

struct Registry {
  std::mutex mutex;
  std::vector<std::pair<std::string, OaFactory>> entries;
};

Registry& registry() {
  static Registry* r = [] {
    auto* reg = new Registry;
    reg->entries.emplace_back(
        "none", [](const OaParams&) { return std::unique_ptr<OaPolicy>(new NoAvoidance); });
    reg->entries.emplace_back(
        "radial", [](const OaParams& p) { return std::unique_ptr<OaPolicy>(new RadialPolicy(p)); });
    reg->entries.emplace_back("radial_tangential", [](const OaParams& p) {
      return std::unique_ptr<OaPolicy>(new RadialTangentialPolicy(p));
    });
    return reg;
  }();
  return *r;
}

}  // namespace

void validate(const OaParams& p) {
  check(std::isfinite(p.robot_radius_m) && p.robot_radius_m >= 0.0, "robot_radius_m",
        "must be finite and >= 0", p.robot_radius_m);
  check(std::isfinite(p.influence_m) && p.influence_m > 0.0, "influence_m",
        "must be finite and > 0", p.influence_m);
  check(std::isfinite(p.gain_m3_s) && p.gain_m3_s >= 0.0, "gain_m3_s", "must be finite and >= 0",
        p.gain_m3_s);
  check(std::isfinite(p.max_speed_m_s) && p.max_speed_m_s >= 0.0, "max_speed_m_s",
        "must be finite and >= 0", p.max_speed_m_s);
  check(std::isfinite(p.tangential_gain) && p.tangential_gain >= 0.0, "tangential_gain",
        "must be finite and >= 0", p.tangential_gain);
}

double repulsion_speed_m_s(const OaParams& p, double clearance_m) {
  if (!(clearance_m < p.influence_m)) {
    return 0.0;  // also NaN
  }
  if (clearance_m <= 0.0) {
    return p.max_speed_m_s;
  }
  const double d = 1.0 / clearance_m - 1.0 / p.influence_m;
  return std::min(p.gain_m3_s * d * d, p.max_speed_m_s);
}

std::vector<std::string> oa_policy_names() {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, factory] : r.entries) {
    names.push_back(name);
  }
  return names;
}

void register_oa_policy(const std::string& name, OaFactory factory) {
  if (name.empty() || !factory) {
    throw std::invalid_argument("register_oa_policy: empty name or factory");
  }
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mutex);
  for (const auto& entry : r.entries) {
    if (entry.first == name) {
      throw std::invalid_argument("register_oa_policy: '" + name + "' is already registered");
    }
  }
  r.entries.emplace_back(name, std::move(factory));
}

std::unique_ptr<OaPolicy> make_oa_policy(const std::string& name, const OaParams& params) {
  validate(params);
  Registry& r = registry();
  OaFactory chosen;
  std::string known;
  {
    std::lock_guard<std::mutex> lock(r.mutex);
    for (const auto& [n, factory] : r.entries) {
      if (n == name) {
        chosen = factory;
        break;
      }
      known += (known.empty() ? "" : ", ") + n;
    }
  }
  if (chosen) {
    return chosen(params);  // outside the lock: a factory may build other policies
  }
  throw std::invalid_argument("unknown obstacle-avoidance policy '" + name + "' (known: " + known +
                              ")");
}

InputResult check_scan(const ScanView& s, std::size_t max_rays) {
  if (!std::isfinite(s.stamp_s) || !std::isfinite(s.angle_min_rad) ||
      !std::isfinite(s.angle_increment_rad) || !std::isfinite(s.range_min_m) ||
      !std::isfinite(s.range_max_m)) {
    return InputResult::kNonFinite;
  }
  if (s.count == 0 || s.count > max_rays || s.ranges_m == nullptr ||
      (s.count > 1 && !(s.angle_increment_rad > 0.0)) || s.range_min_m < 0.0 ||
      !(s.range_max_m > s.range_min_m) || std::abs(s.angle_min_rad) > 10.0 ||
      s.angle_increment_rad * static_cast<double>(s.count) > 7.0) {
    return InputResult::kOutOfRange;
  }
  return InputResult::kAccepted;
}

ClosestReturn closest_return(const ScanView& s) {
  ClosestReturn best;
  for (std::size_t k = 0; k < s.count; ++k) {
    const double range = s.ranges_m[k];
    if (!(range >= s.range_min_m && range <= s.range_max_m)) {
      continue;  // no return (range_max + 1), NaN, or below the minimum
    }
    if (!best.found || range < best.range_m) {
      best.found = true;
      best.range_m = range;
      best.bearing_rad = s.angle_min_rad + static_cast<double>(k) * s.angle_increment_rad;
    }
  }
  return best;
}

}  // namespace coop::ugv

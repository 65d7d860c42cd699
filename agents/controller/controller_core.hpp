/// @file
/// ControllerCore: everything the controller agent does between its topics and the control
/// library, without DDS: input validation and staleness, the active set (alive and localized
/// UGVs), the weighting-gain fallback, and one control cycle per new estimate.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "coop/control/controller.hpp"
#include "task_controller.hpp"

namespace coop::controller {

/// The localizer's estimate of one camera frame (coop::RelativeEstimates).
struct EstimateInput {
  double sim_time_s = 0.0;
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  ///< R_A, body -> world
  Eigen::Vector3d omega_body_rad_s = Eigen::Vector3d::Zero();
  struct Ugv {
    std::uint32_t id = 0;
    Eigen::Vector3d position_c_m = Eigen::Vector3d::Zero();  ///< feature point, camera frame
    bool localized = false;  ///< track TRACKING or COASTING (TENTATIVE and LOST are not)
  };
  std::vector<Ugv> ugvs;
};

/// One UGV's obstacle-avoidance term (coop::ObstacleAvoidance).
struct OaInput {
  std::uint32_t id = 0;
  double sim_time_s = 0.0;
  std::int64_t wall_time_ns = 0;
  Eigen::Vector2d v_oa_m_s = Eigen::Vector2d::Zero();
};

/// The broadcast weighting gain (coop::WeightingGain).
struct GainInput {
  double sim_time_s = 0.0;
  std::int64_t wall_time_ns = 0;
  double w_g = 1.0;
};

struct ControllerCoreConfig {
  std::vector<std::uint32_t> team_ids;  ///< robot ids of the team; others are ignored
  double estimate_timeout_s = 0.2;      ///< older estimate: safe command, flag stale estimate
  double gain_timeout_s = 0.25;         ///< older w_G (Scheme 2a): fall back to Scheme 1
  /// Lockstep: a step at `now` uses the newest w_G stamped strictly before `now`. The weighting
  /// agent computes the current tick's w_G beside this controller, so whether it arrived before
  /// the step is a race; the previous tick's is always there (the tick's marks).
  bool gain_from_earlier_ticks = false;
  double alive_timeout_s = 0.5;      ///< a UGV whose v_oa stopped this long ago is dead
  double command_valid_for_s = 0.2;  ///< validity stamped on every command
  double max_uav_speed_m_s = 1.0;    ///< commands are scaled down to this (flag saturated)
  double max_ugv_speed_m_s = 0.4;
  /// An input stamped more than this past the latest cycle's time is refused: it would stay
  /// fresh that long, and commands stamped with it would shut out the robots' honest ones.
  double max_input_lead_s = 1.0;
  /// Liveliness lease of the coop/ugv/oa writers (QoS "presence"), only named in the log line
  /// of a UGV dropped for lost liveliness; 0 = unknown (not named).
  double liveliness_lease_s = 0.25;
  /// Run the task in a virtual level camera: the features are those a camera with the UAV's
  /// yaw but no roll/pitch would see (the relative positions are attitude-free already), and
  /// only the yaw rate enters J_omega. An underactuated quadrotor must tilt to accelerate; with
  /// the real tilted camera that tilt itself moves the image and closes a destabilizing loop.
  bool virtual_level_camera = true;
  control::ControllerParams control;  ///< camera extrinsics, guards, damping, capacity
};

/// What one cycle produced.
struct CycleResult {
  double sim_time_s = 0.0;  ///< the estimate's sim time (commands are stamped with it)
  Eigen::Vector3d v_A_m_s = Eigen::Vector3d::Zero();
  std::vector<std::pair<std::uint32_t, Eigen::Vector2d>> ugv_commands;  ///< every team UGV
  std::vector<std::uint32_t> active;  ///< the active set, in the order used
  std::vector<Eigen::Vector3d> r_world_m;
  std::vector<Eigen::Vector2d> v_oa_m_s;
  std::vector<std::int64_t> v_oa_wall_ns;
  control::Scheme scheme_used = control::Scheme::kScheme2;
  std::optional<double> w_G_broadcast;
  std::int64_t w_G_wall_ns = 0;
  std::uint32_t flags = 0;  ///< kTaskFlag* bits of idl/task.idl
  const control::StepOutput* output = nullptr;
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_body_rad_s = Eigen::Vector3d::Zero();
  std::vector<std::string> events;  ///< active-set changes, fallbacks (log each once)
  double cycle_time_us = 0.0;
};

/// Plausibility bounds of a mission received at run time (beyond control::check_mission, which
/// only asks for finite, positive values): a gain of 1e300 is finite but would overflow the
/// control law. Every scenario and mission in this repository is far inside them.
struct MissionBounds {
  double max_gain_1_s = 100.0;    ///< k_p (each axis) and k_s
  double max_sigma_star = 10.0;   ///< |sigma*| (normalized image coordinates)
  double max_gamma_star = 100.0;  ///< gamma*
  double max_formation_radius_m = 100.0;
  double max_nav_speed_m_s = 10.0;  ///< |v_nav|
  double max_weight = 1e6;          ///< w_A (each axis) and w_G
  double max_k_oa_s_m = 1e4;
};

/// control::check_mission, then the bounds; nullopt if the mission is acceptable, else
/// "<parameter> <requirement> (got <value>)".
std::optional<std::string> check_mission_plausible(const control::Mission& mission,
                                                   const MissionBounds& bounds = {});

/// Flag bits (same values as idl/task.idl).
inline constexpr std::uint32_t kFlagSafeCommand = 1;
inline constexpr std::uint32_t kFlagDamping = 2;
inline constexpr std::uint32_t kFlagSaturated = 4;
inline constexpr std::uint32_t kFlagStaleGain = 8;
inline constexpr std::uint32_t kFlagStaleEstimate = 16;

class ControllerCore {
 public:
  /// Throws std::invalid_argument for a bad configuration or mission (naming the parameter).
  ControllerCore(ControllerCoreConfig config, std::unique_ptr<TaskController> controller,
                 const control::Mission& mission);

  /// Each input returns false when rejected (non-finite, absurd, stamped in the future, unknown
  /// id); rejections are counted in rejected() (unknown ids in unknown_ids()) and never applied.
  /// An estimate is refused whole if any of its UGV entries is non-finite or absurd, or if none
  /// of them is a team UGV; entries of unknown ids are dropped from an otherwise good one (which
  /// then also returns false).
  bool on_estimate(const EstimateInput& estimate);
  bool on_oa(const OaInput& oa);
  bool on_gain(const GainInput& gain);
  /// The DDS liveliness of the writer of UGV `id`'s v_oa changed. While lost, the UGV is out of
  /// the active set (besides the alive_timeout_s rule); the next accepted on_oa for it (or
  /// `alive` = true) ends that. The resulting active-set change is logged once in the next
  /// cycle's events, with the reason. Returns false for an unknown id (ignored, remembered in
  /// unknown_ids()).
  bool on_ugv_liveliness(std::uint32_t id, bool alive);
  /// True while UGV `id`'s v_oa writer is reported not alive (and no sample came since).
  bool liveliness_lost(std::uint32_t id) const { return liveliness_lost_.count(id) != 0; }
  /// Replaces the mission if it is valid (check_mission_plausible: control::check_mission plus
  /// plausibility bounds); otherwise keeps the current one and says why.
  bool set_mission(const control::Mission& mission, std::string* why);

  /// Runs one cycle if a new estimate arrived since the last one, or if the last estimate went
  /// stale (then a safe command). `now_s` is the current sim time. Returns nullptr otherwise.
  const CycleResult* cycle(double now_s);

  const control::Mission& mission() const { return mission_; }
  const char* kind() const { return controller_->kind(); }
  std::uint64_t rejected() const { return rejected_; }
  /// Estimates stored for the next cycle so far (all but the refused ones).
  std::uint64_t estimates_stored() const { return estimates_stored_; }
  /// Robot ids seen but not in the team (each reported once by the caller; the first 64).
  const std::set<std::uint32_t>& unknown_ids() const { return unknown_ids_; }

 private:
  bool known(std::uint32_t id);
  bool from_future(double stamp_s) const {
    return has_now_ && stamp_s > now_s_ + config_.max_input_lead_s;
  }
  void safe(CycleResult& r, std::uint32_t flags);

  ControllerCoreConfig config_;
  std::unique_ptr<TaskController> controller_;
  control::Mission mission_;
  std::optional<EstimateInput> estimate_;
  bool estimate_fresh_ = false;
  bool stale_reported_ = false;
  std::map<std::uint32_t, OaInput> oa_;
  std::set<std::uint32_t> liveliness_lost_;
  std::optional<GainInput> gain_;
  std::optional<GainInput> gain_before_;  ///< the sample gain_ replaced
  std::vector<std::uint32_t> last_active_;
  bool gain_fallback_reported_ = false;
  std::uint64_t rejected_ = 0;
  std::uint64_t estimates_stored_ = 0;
  bool has_now_ = false;
  double now_s_ = 0.0;  ///< time of the latest cycle()
  std::set<std::uint32_t> unknown_ids_;
  std::set<std::uint32_t> team_;
  control::StepInput input_;
  control::StepOutput safe_output_;
  CycleResult result_;
};

/// Which writer published each UGV's latest v_oa, so that a writer's liveliness change (which
/// names the writer, not the robot) can be applied to its robots. DDS-free: a writer is its
/// 16-byte publication handle. One writer may publish several robots; a robot belongs to the
/// writer of its latest sample, so a late "not alive" of a replaced writer (the killed process
/// of a restarted agent) does not touch the robot, and an unmapped writer maps to no robot.
class OaWriters {
 public:
  using Key = std::array<std::uint8_t, 16>;
  void note_sample(const Key& writer, std::uint32_t id) { writer_of_[id] = writer; }
  /// The robots whose latest v_oa came from `writer` (empty: the event is to be ignored).
  std::vector<std::uint32_t> robots_of(const Key& writer) const {
    std::vector<std::uint32_t> ids;
    for (const auto& [id, w] : writer_of_) {
      if (w == writer) ids.push_back(id);
    }
    return ids;
  }

 private:
  std::map<std::uint32_t, Key> writer_of_;
};

}  // namespace coop::controller

/// @file
/// The one table of every coop topic: name, IDL type, QoS profile (in coop_profiles.xml),
/// nominal rate and deadline. Everything else (agents, coopctl, recorders) reads it from here.
#pragma once

#include <array>
#include <string_view>

#include "commandsPubSubTypes.h"
#include "estimationPubSubTypes.h"
#include "hostPubSubTypes.h"
#include "sensorsPubSubTypes.h"
#include "simPubSubTypes.h"
#include "statusPubSubTypes.h"
#include "taskPubSubTypes.h"

namespace coop::dds {

/// Untyped description of a topic, for listing and tooling.
struct TopicInfo {
  std::string_view name;       ///< DDS topic name
  std::string_view type_name;  ///< fully scoped IDL type, e.g. "coop::Imu"
  std::string_view idl_file;   ///< the idl/ file that declares the type
  std::string_view qos;        ///< endpoint profile name in coop_profiles.xml
  double rate_hz;              ///< nominal rate (0 = aperiodic)
  double deadline_s;           ///< offered/requested deadline (0 = none)
  bool keyed;                  ///< one instance per robot / agent
};

/// A topic bound to its generated type support, for the typed Writer/Reader.
template <class T, class PubSub>
struct TopicDef {
  using Type = T;
  using PubSubType = PubSub;
  TopicInfo info;
};

// X(id, topic name, type, idl file, qos profile, rate Hz, deadline s, keyed)
// coop/sim/uav_velocity and coop/sim/ugv_velocity are the actuators of the ideal-kinematics
// mode (the paper's MATLAB setting): the robot agents forward the velocity they would realize
// (v_A; v_G,i + v_oa,i) to the simulator instead of rotor and wheel speeds.
// Deadlines: the controller's commands must arrive at least every 50 ms (5 periods at 100 Hz):
// a missed deadline hands ownership to the standby controller. The robot agents treat a command
// older than its valid_for_s as stale in any case. The actuator commands (profile "actuator",
// one writer per robot) have none: the simulator judges them stale itself.
#define COOP_TOPICS(X)                                                                             \
  X(kSimClock, "coop/sim/clock", SimClock, "sim.idl", "stream", 100.0, 0.0, false)                 \
  X(kStepDone, "coop/sim/step_done", StepDone, "sim.idl", "lockstep", 0.0, 0.0, true)              \
  X(kGroundTruth, "coop/sim/ground_truth", GroundTruth, "sim.idl", "stream", 100.0, 0.0, false)    \
  X(kImu, "coop/uav/imu", Imu, "sensors.idl", "stream", 200.0, 0.0, false)                         \
  X(kAltimeter, "coop/uav/altimeter", Altimeter, "sensors.idl", "stream", 50.0, 0.0, false)        \
  X(kVelocitySensor, "coop/uav/velocity", VelocitySensor, "sensors.idl", "stream", 50.0, 0.0,      \
    false)                                                                                         \
  X(kCamera, "coop/uav/camera", CameraFeatures, "sensors.idl", "stream", 30.0, 0.0, false)         \
  X(kEncoders, "coop/ugv/encoders", WheelEncoders, "sensors.idl", "stream", 100.0, 0.0, true)      \
  X(kLaserScan, "coop/ugv/scan", LaserScan, "sensors.idl", "stream", 10.0, 0.0, true)              \
  X(kRotorCmd, "coop/uav/rotor_cmd", RotorSpeedCommand, "commands.idl", "actuator", 500.0, 0.0,    \
    false)                                                                                         \
  X(kWheelCmd, "coop/ugv/wheel_cmd", WheelSpeedCommand, "commands.idl", "actuator", 100.0, 0.0,    \
    true)                                                                                          \
  X(kUavVelocityCmd, "coop/uav/velocity_cmd", UavVelocityCommand, "commands.idl", "command",       \
    100.0, 0.05, false)                                                                            \
  X(kUgvVelocityCmd, "coop/ugv/velocity_cmd", UgvVelocityCommand, "commands.idl", "command",       \
    100.0, 0.05, true)                                                                             \
  X(kUavActuation, "coop/sim/uav_velocity", UavVelocityCommand, "commands.idl", "actuator", 100.0, \
    0.0, false)                                                                                    \
  X(kUgvActuation, "coop/sim/ugv_velocity", UgvVelocityCommand, "commands.idl", "actuator", 100.0, \
    0.0, true)                                                                                     \
  X(kOdometry, "coop/ugv/odometry", Odometry, "estimation.idl", "stream", 100.0, 0.0, true)        \
  X(kEstimates, "coop/localizer/estimates", RelativeEstimates, "estimation.idl", "stream", 30.0,   \
    0.0, false)                                                                                    \
  X(kObstacleAvoidance, "coop/ugv/oa", ObstacleAvoidance, "task.idl", "presence", 100.0, 0.0,      \
    true)                                                                                          \
  X(kWeightingGain, "coop/weighting/gain", WeightingGain, "task.idl", "stream", 100.0, 0.0, false) \
  X(kMission, "coop/mission", MissionSettings, "task.idl", "state", 0.0, 0.0, false)               \
  X(kTaskStatus, "coop/controller/status", TaskStatus, "task.idl", "stream", 100.0, 0.0, false)    \
  X(kAgentStatus, "coop/status", AgentStatus, "status.idl", "status", 2.0, 0.0, true)              \
  X(kTeamEvents, "coop/events", TeamEvent, "status.idl", "event", 0.0, 0.0, false)                 \
  X(kFaultRequest, "coop/faults/request", FaultRequest, "status.idl", "event", 0.0, 0.0, false)    \
  X(kHostCommand, "coop/host/command", HostCommand, "host.idl", "host_command", 0.0, 0.0, true)    \
  X(kHostStatus, "coop/host/status", HostStatus, "host.idl", "host_status", 0.0, 0.0, true)

namespace topics {
#define COOP_DECLARE_TOPIC(id, name, type, idl, qos, rate, deadline, keyed) \
  inline const TopicDef<::coop::type, ::coop::type##PubSubType> id{         \
      {name, "coop::" #type, idl, qos, rate, deadline, keyed}};
COOP_TOPICS(COOP_DECLARE_TOPIC)
#undef COOP_DECLARE_TOPIC
}  // namespace topics

/// Every topic of the table, in declaration order.
inline const auto& all_topics() {
#define COOP_LIST_TOPIC(id, name, type, idl, qos, rate, deadline, keyed) topics::id.info,
  static const std::array kAll{COOP_TOPICS(COOP_LIST_TOPIC)};
#undef COOP_LIST_TOPIC
  return kAll;
}

/// The entry for a topic name, or nullptr.
const TopicInfo* find_topic(std::string_view name);

}  // namespace coop::dds

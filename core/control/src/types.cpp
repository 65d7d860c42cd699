#include "coop/control/types.hpp"

namespace coop::control {

const char* to_string(Status status) {
  switch (status) {
    case Status::kOk:
      return "ok";
    case Status::kBadInput:
      return "bad_input";
    case Status::kBadMission:
      return "bad_mission";
    case Status::kTooFewUgvs:
      return "too_few_ugvs";
    case Status::kBehindCamera:
      return "behind_camera";
    case Status::kDegenerate:
      return "degenerate";
  }
  return "unknown";
}

const char* to_string(Scheme scheme) {
  switch (scheme) {
    case Scheme::kScheme1:
      return "scheme1";
    case Scheme::kScheme2:
      return "scheme2";
    case Scheme::kScheme2Adaptive:
      return "scheme2_adaptive";
  }
  return "unknown";
}

}  // namespace coop::control

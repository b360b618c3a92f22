#include <akfilc/daemon/lifecycle.hpp>

namespace akfilc::daemon {

const char* to_string(Lifecycle s) noexcept {
  switch (s) {
    case Lifecycle::init:
      return "Init";
    case Lifecycle::connecting:
      return "Connecting";
    case Lifecycle::idle:
      return "Idle";
    case Lifecycle::homing:
      return "Homing";
    case Lifecycle::running:
      return "Running";
    case Lifecycle::learning:
      return "Learning";
    case Lifecycle::finished:
      return "Finished";
    case Lifecycle::fault:
      return "Fault";
    case Lifecycle::stopped:
      return "Stopped";
    case Lifecycle::paused:
      return "Paused";
  }
  return "?";
}

const char* to_string(FaultReason r) noexcept {
  switch (r) {
    case FaultReason::none:
      return "none";
    case FaultReason::bring_up_failed:
      return "drives did not reach Operation enabled";
    case FaultReason::following_error:
      return "following error above the axis limit";
    case FaultReason::drive_fault:
      return "drive reports a fault";
    case FaultReason::emcy:
      return "EMCY from a drive";
    case FaultReason::heartbeat_lost:
      return "drive heartbeat lost";
    case FaultReason::bus_off:
      return "CAN bus off";
    case FaultReason::boot_up:
      return "drive rebooted";
    case FaultReason::divergence:
      return "learning diverged";
    case FaultReason::error_passive:
      return "CAN bus error-passive";
    case FaultReason::commissioning:
      return "drive commissioning by SDO failed";
    case FaultReason::homing_error:
      return "homing error";
    case FaultReason::homing_timeout:
      return "homing timeout";
    case FaultReason::homing_mode:
      return "homing mode switch failed";
  }
  return "?";
}

}  // namespace akfilc::daemon

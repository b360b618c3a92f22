#pragma once
// The daemon's lifecycle as operators see it, the faults that end a run, and the events the loop
// thread sends the slow side (through a lock-free ring: the loop never logs).
//
//   Init -> Connecting (NMT, drives to Operation enabled) -> Idle -> Homing -> Running(i)
//        -> Learning -> Homing -> ... -> Finished;  Paused at home on request;
//   Fault from anywhere (quick stop, disable, the trial is not learned from); an operator's
//   reset-fault goes back to Connecting and runs the interrupted trial again from its start.

#include <cstdint>

#include <akfilc/drive/sdo_failure.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::daemon {

enum class Lifecycle : std::uint8_t {
  init,
  connecting,
  idle,
  homing,
  running,
  learning,
  finished,
  fault,
  stopped,
  paused,  ///< at home, drives enabled: a pause command holds the next trial until resume
};
const char* to_string(Lifecycle s) noexcept;

enum class FaultReason : std::uint8_t {
  none,
  bring_up_failed,
  following_error,
  drive_fault,
  emcy,
  heartbeat_lost,
  bus_off,
  boot_up,
  divergence,
  error_passive,
  commissioning,   ///< a drive's SDO commissioning failed (Event::sdo says which object, why)
  homing_error,    ///< statusword bit 13 in homing mode (Event::code: the statusword)
  homing_timeout,  ///< homing not attained within axes[].homing.timeout
  homing_mode,     ///< the switch to homing mode or back failed (Event::sdo says why)
};
const char* to_string(FaultReason r) noexcept;

/// What the loop tells the slow side, through the event ring.
struct Event {
  enum class Type : std::uint8_t {
    state,
    fault,
    realtime,
    learning_late,
    trial_rejected,
    learning_reset,
    fault_cleared,  ///< reset by command: `reason` is the fault that was cleared
  } type = Type::state;
  Lifecycle state = Lifecycle::init;
  FaultReason reason = FaultReason::none;
  std::int32_t trial = -1;
  std::int32_t axis = -1;
  std::uint16_t code = 0;  ///< EMCY error code
  /// The following error [m], the heartbeat's silence [s], the bad-sample fraction.
  double value = 0.0;
  runtime::RealtimeResult rt{};
  drive::SdoFailure sdo{};  ///< commissioning: the object, the values, the abort code

  static Event of(Type type, std::int64_t trial) noexcept {
    Event e;
    e.type = type;
    e.trial = static_cast<std::int32_t>(trial);
    return e;
  }
};

}  // namespace akfilc::daemon

#pragma once
// The loop thread's phases. Each maps to one lifecycle state (lifecycle_of): the loop publishes
// the state by entering a phase, nowhere else.

#include <cstdint>

#include <akfilc/daemon/lifecycle.hpp>

namespace akfilc::daemon {

enum class Phase : std::uint8_t {
  connecting,  ///< bringing the drives up (first, or after a fault reset)
  idle,        ///< at home, holding for a start command
  learning,    ///< at home, waiting for the learner's input of the next trial
  paused,      ///< at home, paused by an operator
  finished,    ///< at home, the planned trials done (when_done: idle)
  homing,      ///< home command sent, SYNC #0 not yet
  running,     ///< a trial's samples
  resetting,   ///< at home, the learner resets learning
  fault,       ///< drives quick-stopped and disabled
  stopped,     ///< stopped on request (the loop ends)
  exited,      ///< the planned trials done (when_done: exit; the loop ends)
};

constexpr Lifecycle lifecycle_of(Phase p) noexcept {
  switch (p) {
    case Phase::connecting:
      return Lifecycle::connecting;
    case Phase::idle:
      return Lifecycle::idle;
    case Phase::learning:
    case Phase::resetting:  // the learner is at work; Idle promises that the reset is done
      return Lifecycle::learning;
    case Phase::paused:
      return Lifecycle::paused;
    case Phase::finished:
    case Phase::exited:
      return Lifecycle::finished;
    case Phase::homing:
      return Lifecycle::homing;
    case Phase::running:
      return Lifecycle::running;
    case Phase::fault:
      return Lifecycle::fault;
    case Phase::stopped:
      return Lifecycle::stopped;
  }
  return Lifecycle::init;
}

/// At home between trials: where the next trial is decided.
constexpr bool at_home(Phase p) noexcept {
  return p == Phase::idle || p == Phase::learning || p == Phase::paused || p == Phase::finished;
}

}  // namespace akfilc::daemon

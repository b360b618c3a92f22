// Operators' commands: each checks the state, then sets an atomic the loop applies at home.

#include <string>

#include "controller_impl.hpp"

namespace akfilc::daemon {

namespace {

const CommandResult kStopping{false, "the daemon is stopping"};

}  // namespace

CommandResult Controller::request_start(std::int64_t n) {
  if (n <= 0 || n > 100000000) return {false, "start needs a number of trials in 1..100000000"};
  SharedState& sh = impl_->shared;
  if (sh.stopping()) return kStopping;
  const Lifecycle s = state();
  switch (s) {
    case Lifecycle::idle:
    case Lifecycle::finished:
    case Lifecycle::paused:
      break;
    case Lifecycle::fault:
      return {false, "in Fault: the drives are disabled"};
    case Lifecycle::homing:
    case Lifecycle::running:
    case Lifecycle::learning:
      return {false, "a run is in progress (trial " + std::to_string(next_trial()) +
                         "): pause it, or wait until it is finished"};
    default:
      return {false, std::string("not ready (") + to_string(s) + ")"};
  }
  if (sh.commands.reset_learning.load(std::memory_order_acquire))
    return {false, "a reset of learning is in progress"};
  sh.commands.start.store(n, std::memory_order_release);
  return {true, "starting " + std::to_string(n) + " trial(s)"};
}

CommandResult Controller::request_pause() {
  SharedState& sh = impl_->shared;
  if (sh.stopping()) return kStopping;
  const Lifecycle s = state();
  if (s == Lifecycle::finished) return {false, "the run is finished: nothing to pause"};
  if (sh.commands.pause.exchange(true, std::memory_order_acq_rel)) return {true, "already paused"};
  if (s == Lifecycle::fault) return {true, "paused: after a fault reset the axes wait at home"};
  return {true, s == Lifecycle::running || s == Lifecycle::homing
                    ? "pausing after trial " + std::to_string(next_trial())
                    : std::string("paused at home")};
}

CommandResult Controller::request_resume() {
  SharedState& sh = impl_->shared;
  if (sh.stopping()) return kStopping;
  // trial.on_persist_failure: pause holds at home whatever an operator says; the reply says so.
  const bool held = sh.persist_hold.load(std::memory_order_acquire);
  const char* const why_held =
      "held at home until the learned state can be written (trial.on_persist_failure: pause); "
      "it goes on by itself once it is";
  if (!sh.commands.pause.exchange(false, std::memory_order_acq_rel))
    return {false, held ? why_held : "not paused"};
  return {true, held ? std::string("resuming, but ") + why_held : std::string("resuming")};
}

CommandResult Controller::request_reset_learning() {
  SharedState& sh = impl_->shared;
  if (sh.stopping()) return kStopping;
  const Lifecycle s = state();
  if (s != Lifecycle::idle && s != Lifecycle::paused && s != Lifecycle::finished) {
    return {false, std::string("only at home (Idle, Paused or Finished), not in ") + to_string(s) +
                       ": pause first"};
  }
  if (sh.commands.reset_learning.exchange(true, std::memory_order_acq_rel))
    return {false, "a reset of learning is already in progress"};
  return {true, "learning reset to the nominal models at trial 0; waiting for a start command"};
}

CommandResult Controller::request_reset_fault() {
  SharedState& sh = impl_->shared;
  if (sh.stopping()) return kStopping;
  if (state() != Lifecycle::fault)
    return {false, std::string("not in Fault (") + to_string(state()) + ")"};
  const FaultReason r = fault_reason();
  if (r == FaultReason::divergence) {
    return {false,
            "learning diverged: the learner has stopped; restart the daemon (it resumes from the "
            "last state persisted before the divergence) or start it with --reset-learning"};
  }
  const can::BusState b = impl_->bus.status().state;
  if (b == can::BusState::bus_off || b == can::BusState::error_passive) {
    return {false, "the CAN bus is still " + std::string(can::to_string(b)) +
                       ": fix the bus (wiring, termination, bit rate) and restart the controller "
                       "(ip link set DEV down; ip link set DEV up) first"};
  }
  if (sh.commands.reset_fault.exchange(true, std::memory_order_acq_rel))
    return {true, "a fault reset is already in progress"};
  return {true, std::string("resetting the fault (") + to_string(r) +
                    "): bringing the drives up again; trial " + std::to_string(next_trial()) +
                    " runs again from its start"};
}

}  // namespace akfilc::daemon

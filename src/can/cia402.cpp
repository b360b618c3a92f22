#include <array>

#include <akfilc/can/cia402.hpp>

namespace akfilc::can::cia402 {

std::string_view to_string(State state) noexcept {
  switch (state) {
    case State::not_ready_to_switch_on:
      return "Not ready to switch on";
    case State::switch_on_disabled:
      return "Switch on disabled";
    case State::ready_to_switch_on:
      return "Ready to switch on";
    case State::switched_on:
      return "Switched on";
    case State::operation_enabled:
      return "Operation enabled";
    case State::quick_stop_active:
      return "Quick stop active";
    case State::fault_reaction_active:
      return "Fault reaction active";
    case State::fault:
      return "Fault";
  }
  return "unknown";
}

std::string_view to_string(Command command) noexcept {
  switch (command) {
    case Command::none:
      return "none";
    case Command::shutdown:
      return "shutdown";
    case Command::switch_on:
      return "switch on";
    case Command::enable_operation:
      return "enable operation";
    case Command::disable_voltage:
      return "disable voltage";
    case Command::quick_stop:
      return "quick stop";
    case Command::fault_reset:
      return "fault reset";
  }
  return "unknown";
}

Command decode_controlword(std::uint16_t c, std::uint16_t previous) noexcept {
  // Bit patterns of CiA 402 table "device control commands" (bits 7, 3, 2, 1, 0).
  if (c & cw::kFaultReset) {
    return (previous & cw::kFaultReset) ? Command::none : Command::fault_reset;
  }
  if (!(c & cw::kEnableVoltage)) {
    return Command::disable_voltage;  // 0xxx xx0x
  }
  if (!(c & cw::kQuickStop)) {
    return Command::quick_stop;  // 0xxx x01x
  }
  if (!(c & cw::kSwitchOn)) {
    return Command::shutdown;  // 0xxx x110
  }
  if (!(c & cw::kEnableOperation)) {
    return Command::switch_on;  // 0xxx 0111
  }
  return Command::enable_operation;  // 0xxx 1111
}

namespace {

struct StateCoding {
  State state;
  std::uint16_t mask;
  std::uint16_t bits;
};

// Table "state coding" of CiA 402: two masks, since bit 5 is undefined in the first four states.
constexpr std::array<StateCoding, 8> kStateCoding = {{
    {State::not_ready_to_switch_on, sw::kMaskWithoutQuickStop, 0x0000},
    {State::switch_on_disabled, sw::kMaskWithoutQuickStop, 0x0040},
    {State::fault_reaction_active, sw::kMaskWithoutQuickStop, 0x000F},
    {State::fault, sw::kMaskWithoutQuickStop, 0x0008},
    {State::ready_to_switch_on, sw::kMaskWithQuickStop, 0x0021},
    {State::switched_on, sw::kMaskWithQuickStop, 0x0023},
    {State::operation_enabled, sw::kMaskWithQuickStop, 0x0027},
    {State::quick_stop_active, sw::kMaskWithQuickStop, 0x0007},
}};

}  // namespace

std::optional<State> state_from_statusword(std::uint16_t s) noexcept {
  for (const StateCoding& c : kStateCoding) {
    if ((s & c.mask) == c.bits) {
      return c.state;
    }
  }
  return std::nullopt;
}

std::uint16_t statusword_bits(State state) noexcept {
  for (const StateCoding& c : kStateCoding) {
    if (c.state == state) {
      return c.bits;
    }
  }
  return 0;
}

std::uint16_t DriveStateMachine::statusword() const noexcept {
  std::uint16_t s = statusword_bits(state_) | sw::kRemote;
  switch (state_) {
    case State::ready_to_switch_on:
    case State::switched_on:
    case State::operation_enabled:
    case State::quick_stop_active:
    case State::fault_reaction_active:
      s |= sw::kVoltageEnabled;
      break;
    default:
      break;
  }
  if (warning_) {
    s |= sw::kWarning;
  }
  if (target_reached_) {
    s |= sw::kTargetReached;
  }
  return s;
}

void DriveStateMachine::initialisation_complete() noexcept {
  if (state_ == State::not_ready_to_switch_on) {
    state_ = State::switch_on_disabled;
  }
}

void DriveStateMachine::fault_detected() noexcept {
  if (state_ != State::fault) {
    state_ = State::fault_reaction_active;
  }
}

void DriveStateMachine::fault_reaction_complete() noexcept {
  if (state_ == State::fault_reaction_active) {
    state_ = State::fault;
  }
}

void DriveStateMachine::quick_stop_complete() noexcept {
  if (state_ == State::quick_stop_active) {
    state_ = State::switch_on_disabled;
  }
}

Command DriveStateMachine::on_controlword(std::uint16_t controlword) noexcept {
  const Command c = decode_controlword(controlword, previous_controlword_);
  previous_controlword_ = controlword;
  switch (state_) {
    case State::not_ready_to_switch_on:
    case State::fault_reaction_active:
      break;  // no command is obeyed until the automatic transitions 1 / 14
    case State::switch_on_disabled:
      if (c == Command::shutdown) {
        state_ = State::ready_to_switch_on;  // 2
      }
      break;
    case State::ready_to_switch_on:
      if (c == Command::switch_on) {
        state_ = State::switched_on;  // 3
      }
      if (c == Command::enable_operation) {
        state_ = State::operation_enabled;  // 3 + 4
      }
      if (c == Command::quick_stop || c == Command::disable_voltage) {
        state_ = State::switch_on_disabled;  // 7
      }
      break;
    case State::switched_on:
      if (c == Command::enable_operation) {
        state_ = State::operation_enabled;  // 4
      }
      if (c == Command::shutdown) {
        state_ = State::ready_to_switch_on;  // 6
      }
      if (c == Command::quick_stop || c == Command::disable_voltage) {
        state_ = State::switch_on_disabled;  // 10
      }
      break;
    case State::operation_enabled:
      if (c == Command::switch_on) {
        state_ = State::switched_on;  // 5
      }
      if (c == Command::shutdown) {
        state_ = State::ready_to_switch_on;  // 8
      }
      if (c == Command::disable_voltage) {
        state_ = State::switch_on_disabled;  // 9
      }
      if (c == Command::quick_stop) {
        state_ = State::quick_stop_active;  // 11
      }
      break;
    case State::quick_stop_active:
      if (c == Command::disable_voltage) {
        state_ = State::switch_on_disabled;  // 12
      }
      break;
    case State::fault:
      if (c == Command::fault_reset) {
        state_ = State::switch_on_disabled;  // 15
      }
      break;
  }
  return c;
}

std::uint16_t DriveMaster::toward_operation_enabled(std::uint16_t statusword,
                                                    FaultPolicy policy) noexcept {
  const auto state = state_from_statusword(statusword);
  if (!state) {
    return choose(cw::kDisableVoltage);  // not a CiA 402 statusword: stay safe
  }
  switch (*state) {
    case State::not_ready_to_switch_on:
    case State::fault_reaction_active:
      return choose(cw::kDisableVoltage);  // wait for the drive's automatic transition
    case State::switch_on_disabled:
      return choose(cw::kShutdown);  // 2
    case State::ready_to_switch_on:
      return choose(cw::kSwitchOnCommand);  // 3
    case State::switched_on:
    case State::operation_enabled:
      return choose(cw::kEnableOperationCommand);  // 4, then hold
    case State::quick_stop_active:
      return choose(cw::kDisableVoltage);  // 12, then up again from Switch on disabled
    case State::fault:
      return policy == FaultPolicy::reset ? fault_reset() : choose(cw::kDisableVoltage);
  }
  return choose(cw::kDisableVoltage);
}

std::uint16_t DriveMaster::fault_reset() noexcept {
  if (last_ & cw::kFaultReset) {
    return choose(cw::kDisableVoltage);  // bit 7 low first
  }
  return choose(cw::kFaultResetCommand);
}

}  // namespace akfilc::can::cia402

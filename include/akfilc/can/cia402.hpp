#pragma once
// The CiA 402 power state machine ("drive state machine", IEC 61800-7-201 fig. 6), both sides:
// the drive's states and statusword, and the master's choice of controlword. Pure logic, no I/O.
//
// Transitions (numbers as in the standard):
//    0  Start                  -> Not ready to switch on   (power on, automatic)
//    1  Not ready to switch on -> Switch on disabled       (self-test done, automatic)
//    2  Switch on disabled     -> Ready to switch on       shutdown
//    3  Ready to switch on     -> Switched on              switch on
//  3+4  Ready to switch on     -> Operation enabled        switch on + enable operation
//    4  Switched on            -> Operation enabled        enable operation
//    5  Operation enabled      -> Switched on              disable operation
//    6  Switched on            -> Ready to switch on       shutdown
//    7  Ready to switch on     -> Switch on disabled       quick stop, disable voltage
//    8  Operation enabled      -> Ready to switch on       shutdown
//    9  Operation enabled      -> Switch on disabled       disable voltage
//   10  Switched on            -> Switch on disabled       quick stop, disable voltage
//   11  Operation enabled      -> Quick stop active        quick stop
//   12  Quick stop active      -> Switch on disabled       disable voltage, or stop completed
//   13  any but Fault          -> Fault reaction active    fault detected
//   14  Fault reaction active  -> Fault                    fault reaction completed
//   15  Fault                  -> Switch on disabled       fault reset (bit 7 rising edge)
// Transition 16 (Quick stop active -> Operation enabled) is optional in the standard and not
// implemented: quick stop option code 2 (stop, then Switch on disabled) is the behaviour.

#include <cstdint>
#include <optional>
#include <string_view>

namespace akfilc::can::cia402 {

enum class State : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
};
std::string_view to_string(State state) noexcept;

// Statusword 0x6041 bits.
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kFault = 1U << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1U << 4;
inline constexpr std::uint16_t kQuickStop = 1U << 5;  // 0: a quick stop is in progress
inline constexpr std::uint16_t kSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kWarning = 1U << 7;
inline constexpr std::uint16_t kRemote = 1U << 9;  // controlword is obeyed
inline constexpr std::uint16_t kTargetReached = 1U << 10;
inline constexpr std::uint16_t kInternalLimitActive = 1U << 11;
// In homing mode (0x6061 = 6): bit 12 homing attained, bit 13 homing error (CiA 402-2 10.3).
inline constexpr std::uint16_t kHomingAttained = 1U << 12;
inline constexpr std::uint16_t kHomingError = 1U << 13;
// The bits that tell the state: states with a defined bit 5 use 0x006F, the others 0x004F.
inline constexpr std::uint16_t kMaskWithQuickStop = 0x006F;
inline constexpr std::uint16_t kMaskWithoutQuickStop = 0x004F;
}  // namespace sw

// Controlword 0x6040 bits and the command patterns.
namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1U << 0;
inline constexpr std::uint16_t kEnableVoltage = 1U << 1;
inline constexpr std::uint16_t kQuickStop = 1U << 2;  // 0: quick stop
inline constexpr std::uint16_t kEnableOperation = 1U << 3;
inline constexpr std::uint16_t kFaultReset = 1U << 7;  // acts on its rising edge
inline constexpr std::uint16_t kHalt = 1U << 8;
inline constexpr std::uint16_t kHomingStart = 1U << 4;  // homing mode: starts on its rising edge

inline constexpr std::uint16_t kShutdown = 0x0006;
inline constexpr std::uint16_t kSwitchOnCommand = 0x0007;  // also "disable operation"
inline constexpr std::uint16_t kDisableOperation = 0x0007;
inline constexpr std::uint16_t kEnableOperationCommand = 0x000F;
inline constexpr std::uint16_t kDisableVoltage = 0x0000;
inline constexpr std::uint16_t kQuickStopCommand = 0x0002;
inline constexpr std::uint16_t kFaultResetCommand = 0x0080;
}  // namespace cw

enum class Command : std::uint8_t {
  none,  // bit 7 held high without an edge: commands are ignored while it is set
  shutdown,
  switch_on,  // = disable operation
  enable_operation,
  disable_voltage,
  quick_stop,
  fault_reset,
};
std::string_view to_string(Command command) noexcept;

// The command a controlword gives, knowing the previous controlword (for bit 7's edge).
Command decode_controlword(std::uint16_t controlword, std::uint16_t previous) noexcept;

// The state a statusword shows; empty for bit patterns no state has.
std::optional<State> state_from_statusword(std::uint16_t statusword) noexcept;
// The bits 0-3, 5, 6 of a state (the masked part of the statusword).
std::uint16_t statusword_bits(State state) noexcept;

// The drive side: its state, the statusword it reports, and its reaction to controlwords and
// to faults. Starts in Not ready to switch on (transition 0).
class DriveStateMachine {
 public:
  [[nodiscard]] State state() const noexcept { return state_; }
  // State bits, plus voltage enabled (whenever the power stage has voltage: Ready to switch on
  // and beyond, and during fault reaction), remote, and warning when set.
  [[nodiscard]] std::uint16_t statusword() const noexcept;
  // True in Operation enabled: the drive applies its command. In Quick stop active it brakes.
  [[nodiscard]] bool operation_enabled() const noexcept {
    return state_ == State::operation_enabled;
  }

  void initialisation_complete() noexcept;  // transition 1
  // Applies a received controlword; returns the command it carried (decoded with bit 7's edge
  // against the previous controlword). A command the current state has no transition for
  // changes nothing: state() tells where the drive went.
  Command on_controlword(std::uint16_t controlword) noexcept;
  void fault_detected() noexcept;           // transition 13
  void fault_reaction_complete() noexcept;  // transition 14
  void quick_stop_complete() noexcept;      // transition 12, automatic
  void set_warning(bool on) noexcept { warning_ = on; }
  void set_target_reached(bool on) noexcept { target_reached_ = on; }

 private:
  State state_ = State::not_ready_to_switch_on;
  std::uint16_t previous_controlword_ = 0;
  bool warning_ = false;
  bool target_reached_ = false;
};

// The master side: which controlword to send next. Keeps the last controlword it chose, so
// that a fault reset is a rising edge of bit 7 (it clears bit 7 for one cycle first if needed).
class DriveMaster {
 public:
  enum class FaultPolicy : std::uint8_t { stay, reset };

  // The next controlword on the way to Operation enabled (shutdown, switch on, enable
  // operation), from the drive's statusword. In Fault it sends disable voltage unless the policy
  // is reset; from Quick stop active it goes through Switch on disabled (transition 12).
  std::uint16_t toward_operation_enabled(std::uint16_t statusword,
                                         FaultPolicy policy = FaultPolicy::stay) noexcept;
  std::uint16_t quick_stop() noexcept { return choose(cw::kQuickStopCommand); }
  std::uint16_t disable_operation() noexcept { return choose(cw::kDisableOperation); }
  std::uint16_t disable_voltage() noexcept { return choose(cw::kDisableVoltage); }
  std::uint16_t shutdown() noexcept { return choose(cw::kShutdown); }
  // 0x0080, or disable voltage first when the last controlword already had bit 7 set (then call
  // again next cycle to make the edge).
  std::uint16_t fault_reset() noexcept;
  [[nodiscard]] std::uint16_t last_controlword() const noexcept { return last_; }

 private:
  std::uint16_t choose(std::uint16_t controlword) noexcept {
    last_ = controlword;
    return controlword;
  }
  std::uint16_t last_ = cw::kDisableVoltage;
};

}  // namespace akfilc::can::cia402

#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/can/cia402.hpp>

namespace akfilc::can::cia402 {

void PrintTo(State s, std::ostream* os) {
  *os << to_string(s);
}
void PrintTo(Command c, std::ostream* os) {
  *os << to_string(c);
}

namespace {

constexpr State kAllStates[] = {
    State::not_ready_to_switch_on, State::switch_on_disabled,
    State::ready_to_switch_on,     State::switched_on,
    State::operation_enabled,      State::quick_stop_active,
    State::fault_reaction_active,  State::fault,
};

TEST(Statusword, StateCodingOfTheStandard) {
  EXPECT_EQ(statusword_bits(State::not_ready_to_switch_on), 0x0000);
  EXPECT_EQ(statusword_bits(State::switch_on_disabled), 0x0040);
  EXPECT_EQ(statusword_bits(State::ready_to_switch_on), 0x0021);
  EXPECT_EQ(statusword_bits(State::switched_on), 0x0023);
  EXPECT_EQ(statusword_bits(State::operation_enabled), 0x0027);
  EXPECT_EQ(statusword_bits(State::quick_stop_active), 0x0007);
  EXPECT_EQ(statusword_bits(State::fault_reaction_active), 0x000F);
  EXPECT_EQ(statusword_bits(State::fault), 0x0008);
}

TEST(Statusword, DecodesIgnoringTheBitsOutsideTheMask) {
  for (State s : kAllStates) {
    const std::uint16_t bits = statusword_bits(s);
    // Bits outside 0x006F never matter; bit 5 does not matter where the mask is 0x004F.
    const bool uses_bit5 = s == State::ready_to_switch_on || s == State::switched_on ||
                           s == State::operation_enabled || s == State::quick_stop_active;
    const std::uint16_t noise = uses_bit5 ? 0xFF90 : 0xFFB0;
    EXPECT_EQ(state_from_statusword(bits), s) << to_string(s);
    EXPECT_EQ(state_from_statusword(static_cast<std::uint16_t>(bits | noise)), s) << to_string(s);
  }
  EXPECT_FALSE(state_from_statusword(0x0001).has_value());
  EXPECT_FALSE(state_from_statusword(0x0003).has_value());
  EXPECT_FALSE(state_from_statusword(0x0041).has_value());
}

TEST(Controlword, CommandPatterns) {
  EXPECT_EQ(decode_controlword(0x0006, 0), Command::shutdown);
  EXPECT_EQ(decode_controlword(0x0007, 0), Command::switch_on);
  EXPECT_EQ(decode_controlword(0x000F, 0), Command::enable_operation);
  EXPECT_EQ(decode_controlword(0x0000, 0), Command::disable_voltage);
  EXPECT_EQ(decode_controlword(0x000D, 0), Command::disable_voltage);  // xx0x
  EXPECT_EQ(decode_controlword(0x0002, 0), Command::quick_stop);
  EXPECT_EQ(decode_controlword(0x000B, 0), Command::quick_stop);  // x01x
  EXPECT_EQ(decode_controlword(0x000E, 0), Command::shutdown);    // x110
  EXPECT_EQ(decode_controlword(0x0106, 0), Command::shutdown);    // halt bit is not a command
  EXPECT_EQ(decode_controlword(0x0080, 0x0000), Command::fault_reset);
  EXPECT_EQ(decode_controlword(0x008F, 0x000F), Command::fault_reset);
  EXPECT_EQ(decode_controlword(0x0080, 0x0080), Command::none);  // no edge
}

// Brings a drive into a state along the standard's transitions.
DriveStateMachine in_state(State target) {
  DriveStateMachine d;
  auto step = [&d](std::uint16_t c) { d.on_controlword(c); };
  if (target == State::not_ready_to_switch_on) {
    return d;
  }
  d.initialisation_complete();
  switch (target) {
    case State::ready_to_switch_on:
      step(0x06);
      break;
    case State::switched_on:
      step(0x06), step(0x07);
      break;
    case State::operation_enabled:
      step(0x06), step(0x07), step(0x0F);
      break;
    case State::quick_stop_active:
      step(0x06), step(0x07), step(0x0F), step(0x02);
      break;
    case State::fault_reaction_active:
      d.fault_detected();
      break;
    case State::fault:
      d.fault_detected();
      d.fault_reaction_complete();
      break;
    default:
      break;
  }
  EXPECT_EQ(d.state(), target);
  return d;
}

using Row = std::tuple<State, std::uint16_t, State>;
class TransitionTable : public testing::TestWithParam<Row> {};

TEST_P(TransitionTable, ControlwordMovesTheDrive) {
  const auto [from, controlword, to] = GetParam();
  DriveStateMachine d = in_state(from);
  d.on_controlword(controlword);
  EXPECT_EQ(d.state(), to) << to_string(from) << " + 0x" << std::hex << controlword;
  EXPECT_EQ(state_from_statusword(d.statusword()), to);
}

constexpr std::uint16_t kShutdown = 0x06, kSwitchOn = 0x07, kEnable = 0x0F, kDisableV = 0x00,
                        kQuick = 0x02, kReset = 0x80;
INSTANTIATE_TEST_SUITE_P(
    Cia402, TransitionTable,
    testing::Values(
        // Not ready to switch on obeys nothing until its self-test completes.
        Row{State::not_ready_to_switch_on, kShutdown, State::not_ready_to_switch_on},
        Row{State::not_ready_to_switch_on, kEnable, State::not_ready_to_switch_on},
        Row{State::switch_on_disabled, kShutdown, State::ready_to_switch_on},  // 2
        Row{State::switch_on_disabled, kSwitchOn, State::switch_on_disabled},
        Row{State::switch_on_disabled, kEnable, State::switch_on_disabled},
        Row{State::switch_on_disabled, kQuick, State::switch_on_disabled},
        Row{State::switch_on_disabled, kReset, State::switch_on_disabled},
        Row{State::ready_to_switch_on, kSwitchOn, State::switched_on},         // 3
        Row{State::ready_to_switch_on, kEnable, State::operation_enabled},     // 3 + 4
        Row{State::ready_to_switch_on, kQuick, State::switch_on_disabled},     // 7
        Row{State::ready_to_switch_on, kDisableV, State::switch_on_disabled},  // 7
        Row{State::ready_to_switch_on, kShutdown, State::ready_to_switch_on},
        Row{State::switched_on, kEnable, State::operation_enabled},     // 4
        Row{State::switched_on, kShutdown, State::ready_to_switch_on},  // 6
        Row{State::switched_on, kQuick, State::switch_on_disabled},     // 10
        Row{State::switched_on, kDisableV, State::switch_on_disabled},  // 10
        Row{State::switched_on, kSwitchOn, State::switched_on},
        Row{State::operation_enabled, kSwitchOn, State::switched_on},         // 5
        Row{State::operation_enabled, kShutdown, State::ready_to_switch_on},  // 8
        Row{State::operation_enabled, kDisableV, State::switch_on_disabled},  // 9
        Row{State::operation_enabled, kQuick, State::quick_stop_active},      // 11
        Row{State::operation_enabled, kEnable, State::operation_enabled},
        Row{State::operation_enabled, 0x010F, State::operation_enabled},      // halt set
        Row{State::quick_stop_active, kDisableV, State::switch_on_disabled},  // 12
        Row{State::quick_stop_active, kEnable, State::quick_stop_active},     // no 16
        Row{State::quick_stop_active, kShutdown, State::quick_stop_active},
        Row{State::fault_reaction_active, kReset, State::fault_reaction_active},
        Row{State::fault_reaction_active, kShutdown, State::fault_reaction_active},
        Row{State::fault, kReset, State::switch_on_disabled},  // 15
        Row{State::fault, 0x008F, State::switch_on_disabled},  // 15: other bits do not matter
        Row{State::fault, kShutdown, State::fault}, Row{State::fault, kEnable, State::fault},
        Row{State::fault, kDisableV, State::fault}));

TEST(DriveStateMachine, AutomaticTransitions) {
  DriveStateMachine d;
  EXPECT_EQ(d.state(), State::not_ready_to_switch_on);  // 0
  d.initialisation_complete();
  EXPECT_EQ(d.state(), State::switch_on_disabled);  // 1
  DriveStateMachine q = in_state(State::quick_stop_active);
  q.quick_stop_complete();
  EXPECT_EQ(q.state(), State::switch_on_disabled);  // 12
}

TEST(DriveStateMachine, FaultFromEveryStateAndResetOnTheRisingEdgeOnly) {
  for (State s : kAllStates) {
    if (s == State::fault) {
      continue;
    }
    DriveStateMachine d = in_state(s);
    d.fault_detected();  // 13
    EXPECT_EQ(d.state(), State::fault_reaction_active) << to_string(s);
    d.on_controlword(kReset);  // ignored while reacting
    EXPECT_EQ(d.state(), State::fault_reaction_active);
    d.fault_reaction_complete();  // 14
    EXPECT_EQ(d.state(), State::fault);
    EXPECT_TRUE(d.statusword() & sw::kFault);
    d.on_controlword(kReset);  // bit 7 still high from before: no edge, no reset
    EXPECT_EQ(d.state(), State::fault) << to_string(s);
    d.on_controlword(kDisableV);
    EXPECT_EQ(d.state(), State::fault);
    d.on_controlword(kReset);  // 15
    EXPECT_EQ(d.state(), State::switch_on_disabled) << to_string(s);
  }
}

TEST(DriveStateMachine, StatuswordExtraBits) {
  DriveStateMachine d = in_state(State::operation_enabled);
  EXPECT_EQ(d.statusword(), 0x0237);  // state 0x27, voltage enabled, remote
  EXPECT_TRUE(d.operation_enabled());
  d.set_warning(true);
  d.set_target_reached(true);
  EXPECT_EQ(d.statusword(), 0x06B7);
  EXPECT_EQ(in_state(State::switch_on_disabled).statusword(), 0x0240);
  EXPECT_EQ(in_state(State::fault).statusword(), 0x0208);
}

// Runs master against drive until the drive is in Operation enabled; the controlwords sent.
std::vector<std::uint16_t> power_up(DriveMaster& m, DriveStateMachine& d,
                                    DriveMaster::FaultPolicy p, int max_steps) {
  std::vector<std::uint16_t> sent;
  for (int i = 0; i < max_steps && d.state() != State::operation_enabled; ++i) {
    sent.push_back(m.toward_operation_enabled(d.statusword(), p));
    d.on_controlword(sent.back());
  }
  return sent;
}

TEST(DriveMaster, BringsTheDriveFromSwitchOnDisabledToOperationEnabled) {
  DriveMaster m;
  DriveStateMachine d = in_state(State::switch_on_disabled);
  const auto sent = power_up(m, d, DriveMaster::FaultPolicy::stay, 10);
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x06, 0x07, 0x0F}));
  EXPECT_EQ(d.state(), State::operation_enabled);
  // And holds it there.
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(m.toward_operation_enabled(d.statusword()), 0x0F);
    d.on_controlword(0x0F);
    EXPECT_EQ(d.state(), State::operation_enabled);
  }
}

TEST(DriveMaster, WaitsForTheDriveToFinishItsSelfTest) {
  DriveMaster m;
  DriveStateMachine d;
  for (int i = 0; i < 3; ++i) {
    const auto c = m.toward_operation_enabled(d.statusword());
    EXPECT_EQ(c, 0x00);
    d.on_controlword(c);
  }
  d.initialisation_complete();
  power_up(m, d, DriveMaster::FaultPolicy::stay, 10);
  EXPECT_EQ(d.state(), State::operation_enabled);
}

TEST(DriveMaster, FaultStaysUnlessResetIsAllowed) {
  DriveMaster m;
  DriveStateMachine d = in_state(State::fault);
  power_up(m, d, DriveMaster::FaultPolicy::stay, 20);
  EXPECT_EQ(d.state(), State::fault);
  const auto sent = power_up(m, d, DriveMaster::FaultPolicy::reset, 20);
  EXPECT_EQ(d.state(), State::operation_enabled);
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x80, 0x06, 0x07, 0x0F}));
}

TEST(DriveMaster, FaultResetMakesAnEdgeEvenAfterBit7WasHigh) {
  DriveMaster m;
  DriveStateMachine d = in_state(State::fault);
  EXPECT_EQ(m.fault_reset(), 0x80);
  // The drive missed that one (it was still reacting, say): the next request must clear bit 7.
  EXPECT_EQ(m.fault_reset(), 0x00);
  d.on_controlword(0x00);
  EXPECT_EQ(m.fault_reset(), 0x80);
  d.on_controlword(0x80);
  EXPECT_EQ(d.state(), State::switch_on_disabled);
}

TEST(DriveMaster, QuickStopThenUpAgain) {
  DriveMaster m;
  DriveStateMachine d = in_state(State::operation_enabled);
  d.on_controlword(m.quick_stop());
  EXPECT_EQ(d.state(), State::quick_stop_active);
  const auto sent = power_up(m, d, DriveMaster::FaultPolicy::stay, 10);
  EXPECT_EQ(sent, (std::vector<std::uint16_t>{0x00, 0x06, 0x07, 0x0F}));
  d.on_controlword(m.disable_operation());
  EXPECT_EQ(d.state(), State::switched_on);
  d.on_controlword(m.shutdown());
  EXPECT_EQ(d.state(), State::ready_to_switch_on);
  d.on_controlword(m.disable_voltage());
  EXPECT_EQ(d.state(), State::switch_on_disabled);
}

}  // namespace
}  // namespace akfilc::can::cia402

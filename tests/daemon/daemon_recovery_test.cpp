// Recovery from a fault by an operator's command (Controller::request_reset_fault, what
// `akf-ilc-ctl reset-fault` sends): an EMCY, a bus-off, an error-passive bus and drives that die
// and come back each fault the daemon safely (quick stop, disable, nothing moves), the reset is
// refused while the cause is still there, and after it the run goes on from the interrupted
// trial, which runs again from its start: every planned trial is run, learned and persisted
// exactly once.
#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

#include <gtest/gtest.h>

#include "daemon_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using daemon::FaultReason;
using daemon::Lifecycle;

namespace {

bool wait_for(const std::function<bool()>& pred, double seconds) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!pred()) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(seconds))
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

can::Frame error_frame(std::uint32_t cls, std::uint8_t d1 = 0) {
  can::Frame f;
  f.error = true;
  f.id = cls;
  f.dlc = 8;
  f.data[1] = d1;
  return f;
}

std::size_t count_id(const std::vector<can::Frame>& frames, std::size_t from, std::uint32_t id) {
  return static_cast<std::size_t>(
      std::count_if(frames.begin() + static_cast<std::ptrdiff_t>(from), frames.end(),
                    [id](const can::Frame& f) { return !f.error && f.id == id; }));
}

constexpr std::uint32_t kSync = 0x080;
constexpr std::uint32_t kRpdo1X = 0x201;

/// Waits in Fault for a while and checks that nothing moves meanwhile: no SYNC, no command.
void expect_nothing_moves_in_fault(test::Harness& h) {
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the stop frames are through
  const std::size_t before = h.frames().size();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // 300 ticks at 1 kHz
  const auto frames = h.frames();
  EXPECT_EQ(count_id(frames, before, kSync), 0U) << "SYNC while in Fault";
  EXPECT_EQ(count_id(frames, before, kRpdo1X), 0U) << "a drive command while in Fault";
  EXPECT_EQ(h.ctl().state(), Lifecycle::fault);
}

/// Every trial 0..n-1 reported once, learned, in order; the state file resumes at n.
void expect_every_trial_once(const std::vector<daemon::TrialReport>& reports, int n,
                             const daemon::DaemonConfig& cfg, const daemon::Controller& ctl) {
  std::printf("%zu trials reported; samples missing %llu, rejected %llu, overruns %llu\n",
              reports.size(), static_cast<unsigned long long>(ctl.stats().missing_feedback.load()),
              static_cast<unsigned long long>(ctl.stats().rejected_samples.load()),
              static_cast<unsigned long long>(ctl.stats().overruns.load()));
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(n));
  // Learned unless its own samples were missing or rejected beyond trial.max_bad_fraction (with
  // the drives in lockstep, only drives that died can cause it); the fault and the reset never
  // cost a trial.
  const double limit = cfg.trial.max_bad_fraction * (cfg.trial.samples + 1);
  for (int i = 0; i < n; ++i) {
    const auto& r = reports[static_cast<std::size_t>(i)];
    EXPECT_EQ(r.trial, i);
    EXPECT_EQ(r.learned, r.bad_samples <= limit)
        << "trial " << i << ": " << r.bad_samples << " bad samples";
  }
  const auto st = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  ASSERT_EQ(st.status, persistence::LoadStatus::loaded) << st.message;
  EXPECT_EQ(st.state.next_trial, n);
}

bool has_event(const std::vector<daemon::Event>& ev, daemon::Event::Type t, FaultReason r) {
  return std::any_of(ev.begin(), ev.end(),
                     [&](const daemon::Event& e) { return e.type == t && e.reason == r; });
}

}  // namespace

TEST(DaemonRecovery, EmcyFaultIsResetByCommandAndEveryPlannedTrialIsRunOnce) {
  auto cfg = test::fast_config(test::fresh_dir("r_emcy"), 6);
  cfg.trial.period = 0.005;  // 1 s trials
  cfg.bus.simulation.faults.emcy_trial = 2;
  cfg.bus.simulation.faults.emcy_sample = 80;
  cfg.bus.simulation.faults.emcy_node = 2;
  cfg.bus.simulation.faults.emcy_code = 0x2310;
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 30.0));
  EXPECT_EQ(h.ctl().fault_reason(), FaultReason::emcy);
  EXPECT_EQ(h.ctl().next_trial(), 2) << "trial 2 is not learned from";
  expect_nothing_moves_in_fault(h);

  const auto r = h.ctl().request_reset_fault();
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_NE(r.reason.find("trial 2"), std::string::npos) << r.reason;
  const auto reports = h.wait(60.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished) << daemon::to_string(h.ctl().fault_reason());
  EXPECT_EQ(h.ctl().fault_reason(), FaultReason::none);
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_once(reports, 6, cfg, h.ctl()));
  EXPECT_TRUE(has_event(h.events(), daemon::Event::Type::fault_cleared, FaultReason::emcy));
  // Learning went on across the fault: the last trial tracks far better than the first.
  for (std::size_t j = 0; j < 2; ++j) EXPECT_LT(reports[5].mae[j], reports[0].mae[j] / 3);
  EXPECT_TRUE(reports[2].learned) << "the interrupted trial, run again: " << reports[2].bad_samples
                                  << " bad samples";
}

TEST(DaemonRecovery, BusOffRefusesTheResetUntilTheBusIsBack) {
  auto cfg = test::fast_config(test::fresh_dir("r_busoff"), 4);
  cfg.trial.period = 0.005;  // 1 s trials
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().next_trial() >= 1; }, 30.0));
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::running; }, 10.0));
  h.inject(error_frame(can::error_class::kBusOff));
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 5.0));
  EXPECT_EQ(h.ctl().fault_reason(), FaultReason::bus_off);
  expect_nothing_moves_in_fault(h);

  const auto refused = h.ctl().request_reset_fault();
  EXPECT_FALSE(refused.accepted);
  EXPECT_NE(refused.reason.find("bus-off"), std::string::npos) << refused.reason;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(h.ctl().state(), Lifecycle::fault) << "a refused reset changes nothing";

  h.inject(error_frame(can::error_class::kRestarted));  // the controller is back on the bus
  ASSERT_TRUE(wait_for([&] { return h.ctl().request_reset_fault().accepted; }, 2.0));
  const auto reports = h.wait(60.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished) << daemon::to_string(h.ctl().fault_reason());
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_once(reports, 4, cfg, h.ctl()));
  EXPECT_TRUE(has_event(h.events(), daemon::Event::Type::fault_cleared, FaultReason::bus_off));
}

TEST(DaemonRecovery, ErrorPassiveFaultsAndIsResetOnceTheBusIsErrorActiveAgain) {
  auto cfg = test::fast_config(test::fresh_dir("r_passive"), 3);
  cfg.trial.period = 0.005;  // 1 s trials
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::running; }, 30.0));
  h.inject(error_frame(can::error_class::kController, can::controller_error::kTxPassive));
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 5.0));
  EXPECT_EQ(h.ctl().fault_reason(), FaultReason::error_passive);
  const auto refused = h.ctl().request_reset_fault();
  EXPECT_FALSE(refused.accepted);
  EXPECT_NE(refused.reason.find("error-passive"), std::string::npos) << refused.reason;

  h.inject(error_frame(can::error_class::kController, can::controller_error::kActive));
  ASSERT_TRUE(wait_for([&] { return h.ctl().request_reset_fault().accepted; }, 2.0));
  const auto reports = h.wait(60.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished) << daemon::to_string(h.ctl().fault_reason());
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_once(reports, 3, cfg, h.ctl()));
}

TEST(DaemonRecovery, DrivesThatDieFaultAndARestartedDriveProcessContinuesAfterAReset) {
  auto cfg = test::fast_config(test::fresh_dir("r_kill"), 5);
  // 1 s trials: the heartbeat loss (0.25 s) is detected within the trial the drives died in, so
  // no trial ends early with its samples missing (it would be reported, not learned from).
  cfg.trial.period = 0.005;
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().next_trial() >= 2; }, 30.0));
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::running; }, 10.0));
  const auto killed = std::chrono::steady_clock::now();
  h.kill_drives();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 5.0));
  const double detect_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  std::printf("drives killed: Fault (%s) after %.3f s (heartbeat timeout %.2f s)\n",
              daemon::to_string(h.ctl().fault_reason()), detect_s, cfg.bus.heartbeat_timeout);
  EXPECT_EQ(h.ctl().fault_reason(), FaultReason::heartbeat_lost);
  const std::int64_t resume = h.ctl().next_trial();
  expect_nothing_moves_in_fault(h);

  // A new drive process (boot-up, pre-operational); the reset NMT-starts and enables it.
  h.restart_drives(cfg, static_cast<int>(resume));
  const auto r = h.ctl().request_reset_fault();
  EXPECT_TRUE(r.accepted) << r.reason;
  const auto reports = h.wait(60.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished) << daemon::to_string(h.ctl().fault_reason());
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_once(reports, 5, cfg, h.ctl()));
  EXPECT_TRUE(
      has_event(h.events(), daemon::Event::Type::fault_cleared, FaultReason::heartbeat_lost));
}

TEST(DaemonRecovery, ResetWhileTheDrivesAreStillGoneFaultsAgainAtTheBringUp) {
  auto cfg = test::fast_config(test::fresh_dir("r_gone"), 3);
  // 1 s trials: the heartbeat loss (0.25 s) is detected within the trial the drives died in, so
  // no trial ends early with its samples missing (it would be reported, not learned from).
  cfg.trial.period = 0.005;
  cfg.bus.bring_up_timeout = 0.5;
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::running; }, 30.0));
  h.kill_drives();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 5.0));
  ASSERT_TRUE(h.ctl().request_reset_fault().accepted);
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::connecting; }, 2.0));
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 5.0));
  // The bring-up's first step, the commissioning by SDO, finds no drive to answer.
  EXPECT_EQ(h.ctl().fault_reason(), FaultReason::commissioning);
  h.drain();
  const daemon::Event* last = nullptr;
  for (const auto& e : h.events()) {
    if (e.type == daemon::Event::Type::fault) last = &e;
  }
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->sdo.kind, drive::SdoFailure::Kind::timeout) << drive::describe(last->sdo);
  expect_nothing_moves_in_fault(h);
  // The drives come back: a second reset brings them up and the run completes.
  h.restart_drives(cfg, 0);
  ASSERT_TRUE(h.ctl().request_reset_fault().accepted);
  const auto reports = h.wait(60.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished) << daemon::to_string(h.ctl().fault_reason());
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_once(reports, 3, cfg, h.ctl()));
}

TEST(DaemonRecovery, APauseGivenInFaultHoldsTheAxesAtHomeAfterTheReset) {
  auto cfg = test::fast_config(test::fresh_dir("r_pause"), 4);
  cfg.trial.period = 0.005;  // 1 s trials
  cfg.bus.simulation.faults.emcy_trial = 1;
  cfg.bus.simulation.faults.emcy_sample = 20;
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 30.0));
  EXPECT_TRUE(h.ctl().request_pause().accepted);
  ASSERT_TRUE(h.ctl().request_reset_fault().accepted);
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::paused; }, 10.0));
  const std::size_t before = h.frames().size();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(count_id(h.frames(), before, kSync), 0U) << "SYNC while paused";
  EXPECT_EQ(h.ctl().next_trial(), 1);
  ASSERT_TRUE(h.ctl().request_resume().accepted);
  const auto reports = h.wait(60.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished);
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_once(reports, 4, cfg, h.ctl()));
}

TEST(DaemonRecovery, ResetIsRefusedOutsideFaultAndAfterADivergence) {
  auto cfg = test::fast_config(test::fresh_dir("r_refuse"), 6);
  for (auto& a : cfg.axes) {
    a.nominal.b[0] *= -1.0;  // wrong sign: learning diverges
    a.following_error_max = 10.0;
  }
  test::Harness h(cfg, nullptr);
  h.stop_on_fault(false);
  h.ctl().start();
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::running; }, 30.0));
  const auto running = h.ctl().request_reset_fault();
  EXPECT_FALSE(running.accepted);
  EXPECT_NE(running.reason.find("not in Fault"), std::string::npos) << running.reason;
  ASSERT_TRUE(wait_for([&] { return h.ctl().state() == Lifecycle::fault; }, 30.0));
  ASSERT_EQ(h.ctl().fault_reason(), FaultReason::divergence);
  const auto diverged = h.ctl().request_reset_fault();
  EXPECT_FALSE(diverged.accepted);
  EXPECT_NE(diverged.reason.find("diverged"), std::string::npos) << diverged.reason;
  h.ctl().request_stop();
  h.wait(10.0);
  EXPECT_EQ(h.ctl().state(), Lifecycle::fault);
}

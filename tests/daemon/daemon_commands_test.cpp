// Operators' commands on the in-process daemon (what akf-ilc-ctl sends over DDS reaches these
// same Controller calls): pause holds the axes at home after the trial in progress and sends
// nothing to the drives, resume continues, start runs n more trials once finished, reset-learning
// goes back to trial 0 and the nominal models, and commands that make no sense now are refused
// with a reason.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "daemon_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using daemon::Lifecycle;

namespace {

using Clock = std::chrono::steady_clock;

/// Drains the harness until pred() or the timeout; true if pred() held.
template <typename Pred>
bool wait_for(test::Harness& h, Pred pred, double timeout_s = 20.0) {
  const auto t0 = Clock::now();
  while (Clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
    h.drain();
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  h.drain();
  return pred();
}

std::size_t syncs(const std::vector<can::Frame>& frames) {
  std::size_t n = 0;
  for (const auto& f : frames) n += f.id == 0x080 && f.dlc <= 1 ? 1 : 0;
  return n;
}

daemon::DaemonConfig idle_config(const std::string& name, int trials) {
  auto cfg = test::fast_config(test::fresh_dir(name), trials);  // 0.2 s trials at 1 kHz
  cfg.trial.when_done = daemon::TrialConfig::WhenDone::idle;
  return cfg;
}

}  // namespace

TEST(DaemonCommands, PauseHoldsAtHomeWithoutASyncAndResumeContinues) {
  auto cfg = idle_config("cmd_pause", 8);
  cfg.trial.learning_timeout = 0.3;  // shorter than the pause: waiting on purpose must not count
  test::Harness h(cfg, nullptr);
  h.ctl().start();
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().next_trial() >= 2; }));
  const auto pause = h.ctl().request_pause();
  ASSERT_TRUE(pause.accepted) << pause.reason;
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::paused; }));
  const std::int64_t held = h.ctl().next_trial();
  const std::size_t syncs_at_pause = syncs(h.frames());
  std::this_thread::sleep_for(std::chrono::milliseconds(600));  // three trials' worth of time
  h.drain();
  EXPECT_EQ(h.ctl().state(), Lifecycle::paused);
  EXPECT_EQ(h.ctl().next_trial(), held) << "a trial ran while paused";
  EXPECT_EQ(syncs(h.frames()), syncs_at_pause) << "SYNC sent while paused: the axes moved";
  EXPECT_TRUE(h.ctl().request_pause().accepted);  // idempotent
  const auto resume = h.ctl().request_resume();
  ASSERT_TRUE(resume.accepted) << resume.reason;
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::finished; }));
  const auto reports = h.wait(1.0);
  ASSERT_EQ(reports.size(), 8U);
  for (std::size_t i = 0; i < reports.size(); ++i) EXPECT_EQ(reports[i].trial, std::int64_t(i));
  for (const auto& e : h.events())
    EXPECT_NE(e.type, daemon::Event::Type::learning_late) << "a pause is not learning being late";
}

TEST(DaemonCommands, APersistHoldSendsNoSyncSaysWhyToResumeAndGoesOnOnceWritten) {
  auto cfg = idle_config("cmd_persist_hold", 4);
  cfg.trial.on_persist_failure = daemon::TrialConfig::OnPersistFailure::pause;
  // The state directory lies under a regular file: every write fails until it is removed.
  std::filesystem::create_directories(cfg.state_dir);
  const std::string blocker = cfg.state_dir + "/blocker";
  { std::ofstream(blocker) << "not a directory"; }
  cfg.state_dir = blocker + "/state";
  test::Harness h(cfg, nullptr);
  h.ctl().start();
  ASSERT_TRUE(wait_for(
      h, [&] { return h.ctl().state() == Lifecycle::paused && h.ctl().persist_status().holding; }));
  const std::int64_t held = h.ctl().next_trial();
  const std::size_t syncs_at_hold = syncs(h.frames());
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // a retry, failing again
  h.drain();
  const daemon::PersistStatus p = h.ctl().persist_status();
  EXPECT_TRUE(p.unsaved && p.holding);
  EXPECT_EQ(p.on_disk_next_trial, -1);
  EXPECT_NE(p.last_error.find("Not a directory"), std::string::npos) << p.last_error;
  EXPECT_EQ(h.ctl().state(), Lifecycle::paused);
  EXPECT_EQ(h.ctl().next_trial(), held) << "a trial ran while the state could not be written";
  EXPECT_EQ(syncs(h.frames()), syncs_at_hold) << "SYNC sent while held: the axes moved";
  const auto resume = h.ctl().request_resume();
  EXPECT_FALSE(resume.accepted);
  EXPECT_NE(resume.reason.find("held at home until the learned state can be written"),
            std::string::npos)
      << resume.reason;

  std::filesystem::remove(blocker);  // the next retry writes and the trials go on by themselves
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::finished; }));
  const auto reports = h.wait(1.0);
  ASSERT_EQ(reports.size(), 4U);
  const daemon::PersistStatus after = h.ctl().persist_status();
  EXPECT_FALSE(after.unsaved || after.holding);
  EXPECT_EQ(after.on_disk_next_trial, 4);
  EXPECT_EQ(after.failures, static_cast<std::uint64_t>(held));  // each trial's write before
  const auto st = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  ASSERT_EQ(st.status, persistence::LoadStatus::loaded) << st.message;
  EXPECT_EQ(st.state.next_trial, 4);
  for (const auto& e : h.events())
    EXPECT_NE(e.type, daemon::Event::Type::learning_late) << "a hold is not learning being late";
}

TEST(DaemonCommands, StartRunsMoreTrialsOnceFinishedAndIsRefusedWhileRunning) {
  auto cfg = idle_config("cmd_start", 2);
  test::Harness h(cfg, nullptr);
  h.ctl().start();
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::finished; }));
  EXPECT_FALSE(h.ctl().done()) << "when_done: idle keeps the daemon up";
  EXPECT_EQ(h.ctl().next_trial(), 2);
  EXPECT_FALSE(h.ctl().request_pause().accepted) << "nothing to pause when finished";
  EXPECT_FALSE(h.ctl().request_start(0).accepted);
  const auto start = h.ctl().request_start(3);
  ASSERT_TRUE(start.accepted) << start.reason;
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::running; }));
  const auto busy = h.ctl().request_start(1);
  EXPECT_FALSE(busy.accepted);
  EXPECT_NE(busy.reason.find("in progress"), std::string::npos) << busy.reason;
  ASSERT_TRUE(wait_for(
      h, [&] { return h.ctl().state() == Lifecycle::finished && h.ctl().next_trial() == 5; }));
  EXPECT_EQ(h.ctl().trials_planned(), 5);
  const auto reports = h.wait(1.0);
  ASSERT_EQ(reports.size(), 5U);
  EXPECT_EQ(reports.back().trial, 4);
  EXPECT_LT(reports.back().mae[0], reports.front().mae[0]) << "learning went on across the start";
}

TEST(DaemonCommands, ResetLearningGoesBackToTrialZeroAndWaitsForStart) {
  auto cfg = idle_config("cmd_reset", 4);
  test::Harness h(cfg, nullptr);
  h.ctl().start();
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().next_trial() >= 1; }));
  const auto refused = h.ctl().request_reset_learning();
  EXPECT_FALSE(refused.accepted) << "reset while a trial runs";
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::finished; }));
  const auto reset = h.ctl().request_reset_learning();
  ASSERT_TRUE(reset.accepted) << reset.reason;
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::idle; }));
  EXPECT_EQ(h.ctl().next_trial(), 0);
  // The fresh state is on disk and the old one kept aside.
  const auto st = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  ASSERT_EQ(st.status, persistence::LoadStatus::loaded) << st.message;
  EXPECT_EQ(st.state.next_trial, 0);
  bool aside = false;
  for (const auto& e : std::filesystem::directory_iterator(cfg.state_dir))
    aside |= e.path().filename().string().find(".reset-") != std::string::npos;
  EXPECT_TRUE(aside) << "the previous learned state must be kept";
  // It waits at home: no trial until a start.
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  h.drain();
  EXPECT_EQ(h.ctl().state(), Lifecycle::idle);
  ASSERT_TRUE(h.ctl().request_start(1).accepted);
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::finished; }));
  const auto reports = h.wait(1.0);
  ASSERT_EQ(reports.size(), 5U);
  EXPECT_EQ(reports[4].trial, 0);
  // Trial 0 again with u_0 = 0: the error is back near the first run's first trial (the plants
  // have drifted a little meanwhile), far above what learning had reached.
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_NEAR(reports[4].mae[j], reports[0].mae[j], 0.2 * reports[0].mae[j]) << "axis " << j;
    EXPECT_GT(reports[4].mae[j], 5 * reports[3].mae[j]) << "axis " << j;
  }
  EXPECT_FALSE(h.ctl().request_resume().accepted) << "not paused";
}

TEST(DaemonCommands, WithoutAutostartTheDrivesWaitEnabledAtHomeForAStart) {
  auto cfg = test::fast_config(test::fresh_dir("cmd_autostart"), 50);
  cfg.trial.autostart = false;  // as the installed service configuration
  test::Harness h(cfg, nullptr);
  h.ctl().start();
  ASSERT_TRUE(wait_for(h, [&] { return h.ctl().state() == Lifecycle::idle; }));
  const std::size_t bring_up_syncs = syncs(h.frames());         // bring-up reads the drives' state
  std::this_thread::sleep_for(std::chrono::milliseconds(400));  // two trials' worth of time
  h.drain();
  EXPECT_EQ(h.ctl().state(), Lifecycle::idle);
  EXPECT_EQ(syncs(h.frames()), bring_up_syncs) << "the machine moved without a start command";
  EXPECT_EQ(h.ctl().trials_planned(), 0);
  ASSERT_TRUE(h.ctl().request_start(2).accepted);
  // when_done: exit (the default): the two trials, then the daemon ends.
  const auto reports = h.wait(20.0);
  ASSERT_EQ(reports.size(), 2U);
  EXPECT_EQ(h.ctl().state(), Lifecycle::finished);
  EXPECT_EQ(syncs(h.frames()), bring_up_syncs + 2U * 201U);
}

// Every signal whose default action would end akf-ilcd, sent by kill(2) to the real daemon
// (label daemon; config/default.yaml shortened to N = 50 at 500 Hz, run until stopped). A stop
// signal stops it as SIGTERM does: exit 0, the lifecycle's Stopped (entered only after the loop
// quick-stopped and disabled the drives), the learned state on disk exactly after the last
// reported trial. An ignored one is logged, and the daemon goes on learning.
#include <csignal>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "process_harness.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using test::Process;

namespace {

const std::string kDaemon = AKFILC_DAEMON_PATH;

long last_trial(const std::string& log) {
  const auto lines = test::trial_lines(log);
  return lines.empty() ? -1 : lines.back().trial;
}

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

/// The learned state's next trial, or -1 when it cannot be loaded (the failure is recorded).
long next_on_disk(const std::string& state, const std::string& cfg) {
  const auto loaded =
      persistence::load_state(state, daemon::learning_hash(daemon::load_daemon_config(cfg)));
  EXPECT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
  return loaded.status == persistence::LoadStatus::loaded
             ? static_cast<long>(loaded.state.next_trial)
             : -1;
}

}  // namespace

class StopSignal : public ::testing::TestWithParam<int> {};

TEST_P(StopSignal, StopsAsSigtermDoesWithTheStateOnDisk) {
  const int sig = GetParam();
  const std::string dir = test::fresh_dir(std::string("signal_") + sigabbrev_np(sig));
  const std::string state = dir + "/state";
  const std::string cfg = test::fast_default_config(dir, state, 0);
  Process d({kDaemon, cfg}, dir + "/run.out", dir + "/run.err");
  ASSERT_TRUE(d.started());
  ASSERT_TRUE(test::wait_until([&] { return last_trial(d.err()) >= 0; }, 60.0)) << d.err();
  d.signal(sig);
  const auto st = d.wait(10.0);
  const std::string log = d.err();
  ASSERT_TRUE(st.exited && st.code == 0) << sigabbrev_np(sig) << ": " << test::describe(st) << "\n"
                                         << log;
  EXPECT_NE(log.find(std::string(strsignal(sig)) + ": stopping after this sample"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("state Stopped"), std::string::npos) << log;
  EXPECT_NE(log.find("summary: "), std::string::npos) << log;
  const long next = next_on_disk(state, cfg);
  EXPECT_EQ(next, last_trial(log) + 1) << log;
  EXPECT_NE(log.find("next trial " + std::to_string(next)), std::string::npos) << log;
}

// SIGTERM itself: DaemonProcess.SigtermMidTrialExitsZeroPersistsAndTheRestartResumes.
INSTANTIATE_TEST_SUITE_P(DaemonSignals, StopSignal,
                         ::testing::Values(SIGHUP, SIGINT, SIGQUIT, SIGXCPU, SIGPWR),
                         [](const auto& p) { return std::string(sigabbrev_np(p.param)); });

TEST(DaemonSignals, IgnoredSignalsLeaveTheRunGoing) {
  const std::string dir = test::fresh_dir("signal_ignored");
  const std::string state = dir + "/state";
  const std::string cfg = test::fast_default_config(dir, state, 0);
  Process d({kDaemon, cfg}, dir + "/run.out", dir + "/run.err");
  ASSERT_TRUE(d.started());
  ASSERT_TRUE(test::wait_until([&] { return last_trial(d.err()) >= 0; }, 60.0)) << d.err();
  // Logged when taken: the test sees each arrive.
  const std::vector<int> logged{SIGUSR1, SIGUSR2, SIGALRM, SIGVTALRM, SIGPROF, SIGIO, SIGSTKFLT};
  // Discarded by the kernel (SIG_IGN): a failing write's SIGPIPE / SIGXFSZ, the queued RT ones.
  const std::vector<int> silent{SIGPIPE, SIGXFSZ, SIGRTMIN, SIGRTMIN + 1, SIGRTMAX};
  for (const int s : silent) d.signal(s);
  for (const int s : logged) d.signal(s);
  ASSERT_TRUE(test::wait_until(
      [&] { return count_of(d.err(), "ignored, it means nothing to akf-ilcd") >= logged.size(); },
      20.0))
      << d.err();
  // Still learning after all of them: another trial ends after the last was taken.
  const long seen = last_trial(d.err());
  ASSERT_TRUE(test::wait_until([&] { return last_trial(d.err()) > seen; }, 30.0)) << d.err();
  ASSERT_TRUE(d.running());
  d.signal(SIGTERM);
  const auto st = d.wait(10.0);
  const std::string log = d.err();
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  for (const int s : logged)
    EXPECT_NE(log.find(std::string("(SIG") + sigabbrev_np(s) + ", from pid "), std::string::npos)
        << sigabbrev_np(s) << " not logged\n"
        << log;
  EXPECT_EQ(count_of(log, "stopping after this sample"), 1U) << log;
  EXPECT_EQ(next_on_disk(state, cfg), last_trial(log) + 1) << log;
}

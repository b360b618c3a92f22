// akf-ilc-ctl against the real akf-ilcd (label dds): what a command does, and both tools
// without a daemon. Each test has a DDS domain of its own (100 + an index; tests/ops only) on
// loopback.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fcntl.h>
#include <map>
#include <regex>
#include <signal.h>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "ops_harness.hpp"
#include "ops_process_support.hpp"
#include <akfilc/dds/client.hpp>
#include <akfilc/dds/domain.hpp>

using namespace akfilc;
using nlohmann::json;
using test::Process;
using namespace akfilc::ops_process_test;

TEST(OpsCtl, StopIsAcceptedAndTheDaemonExitsZeroWithTheDrivesDisabled) {
  constexpr int kDomain = 103;
  const std::string dir = test::fresh_dir("ops_stop");
  Process d({test::kDaemon, test::ops_config(dir, kDomain, 0)}, dir + "/daemon.out",
            dir + "/daemon.err");
  Process mon(test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                           {"--json", "--until-state", "stopped", "--duration", "60"}),
              dir + "/monitor.out", dir + "/monitor.err");
  ASSERT_TRUE(trial_logged(d, 1));
  // No --machine: the only daemon on the domain is found by its state.
  const auto r = ctl(kDomain, dir, "stop", {"--sender", "ops-test", "stop"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_NE(r.out.find("gantry-sim: stop accepted: stopping: drives quick-stopped and disabled"),
            std::string::npos)
      << r.out;
  const auto st = d.wait(10.0);
  const std::string log = d.err();
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  EXPECT_NE(log.find("command stop from 'ops-test'"), std::string::npos) << log;
  EXPECT_NE(log.find("stop command: stopping after this sample"), std::string::npos) << log;
  EXPECT_NE(log.find("state Stopped"), std::string::npos) << log;

  const auto mst = mon.wait(10.0);
  ASSERT_TRUE(mst.exited && mst.code == 0) << test::describe(mst) << "\n" << mon.err();
  const auto states = test::of_topic(test::json_lines(mon.out()), "akfilc/state");
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back()["state"], "Stopped") << mon.out();
  const auto replies = test::of_topic(test::json_lines(mon.out()), "akfilc/command_reply");
  ASSERT_EQ(replies.size(), 1U) << mon.out();
  EXPECT_TRUE(replies[0]["accepted"].get<bool>());
}

namespace {

// (e) and pause: while trials run, start and resume are refused; a pause holds at home after
// the trial in progress and nothing runs until resume. The trial it was held after: at_pause.
void pause_and_resume(Process& d, int domain, const std::string& dir, long& at_pause) {
  auto r = ctl(domain, dir, "start_running", {"start", "3"});
  ASSERT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("rejected start 3: a run is in progress"), std::string::npos) << r.err;
  r = ctl(domain, dir, "resume_running", {"resume"});
  ASSERT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("rejected resume: not paused"), std::string::npos) << r.err;

  // pause: the trial in progress completes, then the daemon holds at home before the next.
  r = ctl(domain, dir, "pause", {"pause"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  // Held before trial P: P - 1 is the last to run.
  at_pause = paused_after(d, 1);
  ASSERT_GE(at_pause, 0) << d.err();
  std::smatch m;
  if (std::regex_search(r.out, m, std::regex("pause accepted: pausing after trial ([0-9]+)"))) {
    // Paused during trial N: N completes, N + 1 is held.
    EXPECT_EQ(std::stol(m[1].str()), at_pause) << r.out << d.err();
  } else {
    // Or between two trials (learning): held before the next.
    EXPECT_NE(r.out.find("pause accepted: paused at home"), std::string::npos) << r.out;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // about five trials' time
  EXPECT_EQ(test::last_trial(d.err()), at_pause) << "a trial ran while paused:\n" << d.err();
  r = ctl(domain, dir, "pause_again", {"pause"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_NE(r.out.find("already paused (state Paused)"), std::string::npos) << r.out;

  // resume: trials continue from the next one.
  r = ctl(domain, dir, "resume", {"resume"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_NE(r.out.find("resume accepted: resuming"), std::string::npos) << r.out;
  ASSERT_TRUE(trial_logged(d, at_pause + 1));
}

// Reset of learning: refused during a trial, accepted at home; nothing runs then without a
// start. lines_before_reset: the trial lines logged before it.
void reset_learning_at_home(Process& d, int domain, const std::string& dir,
                            std::size_t& lines_before_reset) {
  auto r = ctl(domain, dir, "reset_running", {"reset-learning"});
  ASSERT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("only at home"), std::string::npos) << r.err;
  r = ctl(domain, dir, "pause2", {"pause"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  ASSERT_GE(paused_after(d, 2), 0) << d.err();
  lines_before_reset = test::trial_lines(d.err()).size();
  r = ctl(domain, dir, "reset", {"reset-learning"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  ASSERT_TRUE(log_has(d, "learning reset: nominal models, trial 0"));
  ASSERT_TRUE(log_has(d, "state Idle (trial 0)"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(test::trial_lines(d.err()).size(), lines_before_reset) << "ran without a start";
}

// start 2: trials 0 and 1 again, trial 0's error as in the first run (the nominal model and no
// input again), then Finished; start 2 once more runs trials 2 and 3.
void start_twice_after_the_reset(Process& d, int domain, const std::string& dir,
                                 const std::vector<test::TrialLine>& first_run,
                                 std::size_t lines_before_reset) {
  auto r = ctl(domain, dir, "start2", {"start", "2"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_NE(r.out.find("start 2 accepted: starting 2 trial(s) (state Idle)"), std::string::npos)
      << r.out;
  ASSERT_TRUE(log_has(d, "state Finished"));
  ASSERT_TRUE(lines_logged(d, lines_before_reset + 2));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto lines = test::trial_lines(d.err());
  ASSERT_EQ(lines.size(), lines_before_reset + 2) << d.err();
  EXPECT_EQ(lines[lines_before_reset].trial, 0);
  EXPECT_EQ(lines[lines_before_reset + 1].trial, 1);
  // The plants drift from trial to trial (the paper's scenario), so "as in the first run" is
  // within 20 %; what was learned before the reset was more than ten times better.
  for (std::size_t j = 0; j < 2; ++j) {
    const double again = lines[lines_before_reset].mae[j];
    EXPECT_NEAR(again, first_run[0].mae[j], 0.2 * first_run[0].mae[j]) << "axis " << j;
    EXPECT_GT(again, 10.0 * lines[lines_before_reset - 1].mae[j]) << "axis " << j;
  }
  r = ctl(domain, dir, "resume_finished", {"resume"});
  EXPECT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  r = ctl(domain, dir, "start2b", {"start", "2"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  ASSERT_TRUE(log_has(d, "state Finished", 30.0, 2));
  ASSERT_TRUE(lines_logged(d, lines_before_reset + 4));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  lines = test::trial_lines(d.err());
  ASSERT_EQ(lines.size(), lines_before_reset + 4) << d.err();
  EXPECT_EQ(lines.back().trial, 3);
}

}  // namespace

// (d) pause holds at home after the trial in progress and runs nothing until resume; reset of
// learning at home starts again from trial 0 with the first trial's error; start N runs N more
// after the run is finished. (e) A command that does not fit the state is rejected with why.
TEST(OpsCtl, PauseResumeResetLearningAndStartDoWhatTheySayAndMisfitsAreRejected) {
  constexpr int kDomain = 104;
  const std::string dir = test::fresh_dir("ops_pause");
  Process d({test::kDaemon, test::ops_config(dir, kDomain, 0)}, dir + "/daemon.out",
            dir + "/daemon.err");
  ASSERT_TRUE(trial_logged(d, 0));
  const auto first_run = test::trial_lines(d.err());
  long at_pause = -1;
  ASSERT_NO_FATAL_FAILURE(pause_and_resume(d, kDomain, dir, at_pause));
  std::size_t lines_before_reset = 0;
  ASSERT_NO_FATAL_FAILURE(reset_learning_at_home(d, kDomain, dir, lines_before_reset));
  ASSERT_NO_FATAL_FAILURE(
      start_twice_after_the_reset(d, kDomain, dir, first_run, lines_before_reset));
  const auto r = ctl(kDomain, dir, "stop", {"stop"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  const auto st = d.wait(10.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
}

// (f) A command for another machine id: akf-ilc-ctl finds no such daemon (exit 3 at its
// timeout); sent anyway on the bus, the daemon ignores it (no reply, nothing done), while the
// same client's command for the daemon's own id is answered.
TEST(OpsCtl, ACommandForAnotherMachineGetsNoReplyAndChangesNothing) {
  constexpr int kDomain = 105;
  const std::string dir = test::fresh_dir("ops_other");
  Process d({test::kDaemon, test::ops_config(dir, kDomain, 0)}, dir + "/daemon.out",
            dir + "/daemon.err");
  ASSERT_TRUE(trial_logged(d, 0));
  auto r = ctl(kDomain, dir, "other", {"--machine", "gantry-other", "--timeout", "1", "stop"});
  ASSERT_TRUE(test::exited_with(r, 3)) << test::describe(r);
  EXPECT_LT(r.seconds, 3.0);
  EXPECT_NE(r.err.find("no akf-ilcd with machine id 'gantry-other'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(seen: gantry-sim)"), std::string::npos) << r.err;

  dds::Participant p(kDomain, test::loopback_xml());
  dds::CommandClient client(p.get());
  const auto own = client.find("gantry-sim", 5.0);
  ASSERT_TRUE(own.has_value());
  dds::CommandRequest req;
  req.machine_id = "gantry-other";
  req.kind = akfilc_dds_STOP;
  req.sender = "ops-test";
  // Null target: written as soon as any command reader (the daemon's) matches.
  const auto other = client.send(req, nullptr, 1.5);
  EXPECT_EQ(other.status, dds::CommandOutcome::Status::no_reply) << other.reason;
  EXPECT_EQ(other.writes, 2);
  const long trial = test::last_trial(d.err());
  ASSERT_TRUE(trial_logged(d, trial + 1)) << "the daemon stopped running trials";
  EXPECT_TRUE(d.running());
  EXPECT_EQ(d.err().find("command stop"), std::string::npos) << d.err();

  req.machine_id = "gantry-sim";
  req.kind = akfilc_dds_PAUSE;
  const auto mine = client.send(req, &*own, 5.0);
  EXPECT_EQ(mine.status, dds::CommandOutcome::Status::accepted) << mine.reason;
  sigterm(d);
}

// The daemon answers a re-sent request id with the same reply and acts once: start 2 sent
// twice under one id runs two trials, not four.
TEST(OpsCtl, ARepeatedRequestIdIsAnsweredAlikeAndActedOnOnce) {
  constexpr int kDomain = 106;
  const std::string dir = test::fresh_dir("ops_dup");
  Process d({test::kDaemon, test::ops_config(dir, kDomain, 2)}, dir + "/daemon.out",
            dir + "/daemon.err");
  ASSERT_TRUE(log_has(d, "state Finished"));
  dds::Participant p(kDomain, test::loopback_xml());
  dds::CommandClient client(p.get());
  const auto target = client.find("gantry-sim", 5.0);
  ASSERT_TRUE(target.has_value());
  dds::CommandRequest req;
  req.machine_id = "gantry-sim";
  req.kind = akfilc_dds_START;
  req.trials = 2;
  req.sender = "ops-test";
  req.request_id = dds::make_request_id();
  const auto a = client.send(req, &*target, 5.0);
  const auto b = client.send(req, &*target, 5.0);
  ASSERT_EQ(a.status, dds::CommandOutcome::Status::accepted) << a.reason;
  ASSERT_EQ(b.status, dds::CommandOutcome::Status::accepted) << b.reason;
  EXPECT_EQ(a.reason, b.reason);
  ASSERT_TRUE(log_has(d, "state Finished", 30.0, 2));
  ASSERT_TRUE(lines_logged(d, 4));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto lines = test::trial_lines(d.err());
  ASSERT_EQ(lines.size(), 4U) << d.err();
  EXPECT_EQ(lines.back().trial, 3);
  EXPECT_EQ(test::count_of(d.err(), "command start 2 trials"), 1U) << d.err();
  sigterm(d);
}

// Without a daemon: exit 3 at the timeout, saying what was looked for; the monitor's exit
// conditions and an empty chart.
TEST(OpsTools, WithoutADaemonCtlExitsThreeAtItsTimeoutAndTheMonitorSaysSo) {
  constexpr int kDomain = 107;
  const std::string dir = test::fresh_dir("ops_nobody");
  auto r = ctl(kDomain, dir, "pause", {"--timeout", "0.5", "pause"});
  ASSERT_TRUE(test::exited_with(r, 3)) << test::describe(r);
  EXPECT_GE(r.seconds, 0.5);
  EXPECT_LT(r.seconds, 3.0);
  EXPECT_NE(r.err.find("no akf-ilcd's state seen on domain 107"), std::string::npos) << r.err;
  r = ctl(kDomain, dir, "pause_m", {"--timeout", "0.5", "--machine", "gantry-sim", "pause"});
  ASSERT_TRUE(test::exited_with(r, 3)) << test::describe(r);
  EXPECT_NE(r.err.find("no akf-ilcd with machine id 'gantry-sim'"), std::string::npos) << r.err;

  const auto mon = [&](const std::string& name, const std::vector<std::string>& args) {
    return test::run_tool(
        test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)), args), dir, name);
  };
  r = mon("until", {"--until-state", "Finished", "--duration", "0.3", "--plain"});
  EXPECT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("before state Finished"), std::string::npos) << r.err;
  const std::string svg = dir + "/empty.svg";
  r = mon("duration", {"--duration", "0.3", "--json", "--plot", svg});
  EXPECT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(test::slurp(svg).find("no trial status received"), std::string::npos);
}

TEST(OpsTools, UsageErrorsExitTwoAndHelpExitsZero) {
  const std::string dir = test::fresh_dir("ops_usage");
  const std::vector<std::vector<std::string>> bad_ctl = {
      {},
      {"frobnicate"},
      {"start"},
      {"start", "0"},
      {"start", "x"},
      {"start", "2", "3"},
      {"pause", "now"},
      {"--timeout", "-1", "stop"},
      {"--domain", "300", "stop"},
      {"--bogus", "stop"},
  };
  int i = 0;
  for (const auto& args : bad_ctl) {
    const auto r =
        test::run_tool(test::concat({test::kCtl}, args), dir, "ctl" + std::to_string(i++));
    EXPECT_TRUE(test::exited_with(r, 2)) << ::testing::PrintToString(args) << test::describe(r);
    EXPECT_NE(r.err.find("usage: akf-ilc-ctl"), std::string::npos) << r.err;
  }
  const std::vector<std::vector<std::string>> bad_monitor = {
      {"--until-state", "Sleeping"}, {"--count", "0"}, {"--duration", "x"},
      {"--json", "--plain"},         {"extra"},        {"--bogus"}};
  for (const auto& args : bad_monitor) {
    const auto r =
        test::run_tool(test::concat({test::kMonitor}, args), dir, "mon" + std::to_string(i++));
    EXPECT_TRUE(test::exited_with(r, 2)) << ::testing::PrintToString(args) << test::describe(r);
  }
  const auto missing =
      test::run_tool({test::kMonitor, "--dds-config", dir + "/none.xml"}, dir, "missing_xml");
  EXPECT_TRUE(test::exited_with(missing, 2)) << test::describe(missing);
  EXPECT_NE(missing.err.find("none.xml"), std::string::npos) << missing.err;
  for (const auto& tool : {test::kCtl, test::kMonitor}) {
    const auto r = test::run_tool({tool, "--help"}, dir, "help");
    EXPECT_TRUE(test::exited_with(r, 0)) << test::describe(r);
    EXPECT_NE(r.out.find("usage:"), std::string::npos);
  }
}

// akf-ilc-monitor and akf-ilc-ctl against the real akf-ilcd (label dds): what an operator sees
// and what a command does. Each test has a DDS domain of its own (100 + an index; tests/ops
// only) on loopback, so that tests running in parallel never see each other's daemons.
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
#include <akfilc/dds/client.hpp>
#include <akfilc/dds/domain.hpp>

using namespace akfilc;
using nlohmann::json;
using test::Process;

namespace {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

/// Waits until the daemon's log has `what` (or the timeout); the log on failure.
::testing::AssertionResult log_has(Process& d, const std::string& what, double timeout_s = 30.0,
                                   std::size_t times = 1) {
  if (test::wait_until([&] { return test::count_of(d.err(), what) >= times; }, timeout_s, 0.01))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << what << "' (x" << times << ") not in the log"
                                       << (d.running() ? "" : " (the daemon has exited)") << ":\n"
                                       << d.err();
}

::testing::AssertionResult trial_logged(Process& d, long trial, double timeout_s = 30.0) {
  if (test::wait_until([&] { return test::last_trial(d.err()) >= trial; }, timeout_s, 0.01))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "trial " << trial << " not reported:\n" << d.err();
}

/// Waits until the daemon's log has `n` trial lines. (Not "state Finished": the loop reaches
/// home before the learner has reported the last trial, so that line may come first.)
::testing::AssertionResult lines_logged(Process& d, std::size_t n, double timeout_s = 30.0) {
  if (test::wait_until([&] { return test::trial_lines(d.err()).size() >= n; }, timeout_s, 0.01))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << n << " trial lines not reported:\n" << d.err();
}

/// Waits for the daemon's `nth` "state Paused (trial P)" and then for the report of trial P - 1
/// (it may follow the state line); returns P - 1, the last trial run before the hold, or -2.
long paused_after(Process& d, std::size_t nth) {
  if (!test::wait_until([&] { return test::count_of(d.err(), "state Paused (trial ") >= nth; },
                        30.0, 0.01))
    return -2;
  static const std::regex re(R"(state Paused \(trial ([0-9]+)\))");
  const std::string log = d.err();
  auto it = std::sregex_iterator(log.begin(), log.end(), re);
  for (std::size_t i = 1; i < nth; ++i) ++it;
  const long held = std::stol((*it)[1].str());
  return trial_logged(d, held - 1) ? held - 1 : -2;
}

/// akf-ilc-ctl on `domain` with `args` (the command last).
test::ToolRun ctl(int domain, const std::string& dir, const std::string& name,
                  const std::vector<std::string>& args) {
  return test::run_tool(test::concat(test::concat({test::kCtl}, test::dds_args(domain)), args), dir,
                        name);
}

/// Stops a daemon by SIGTERM; it must exit 0.
void sigterm(Process& d) {
  d.signal(SIGTERM);
  const auto st = d.wait(15.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
}

}  // namespace

// (a) Every trial's status of both axes reaches --json, in order, with the daemon's own numbers
// (its trials.csv), and learning shows in them; the latency from the trial's last sample to the
// monitor is measured; --plot draws both axes.
TEST(OpsMonitor, JsonGetsEveryTrialOfBothAxesInOrderWithTheDaemonsNumbers) {
  constexpr int kDomain = 101;
  constexpr int kTrials = 6;
  const std::string dir = test::fresh_dir("ops_json");
  const std::string cfg = test::ops_config(dir, kDomain, kTrials);
  const std::string svg = dir + "/convergence.svg";
  // Until Finished: the monitor must then also have the last trial's status, which the daemon
  // publishes a little after the state.
  Process mon(
      test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                   {"--json", "--until-state", "Finished", "--duration", "60", "--plot", svg}),
      dir + "/monitor.out", dir + "/monitor.err");
  // The readers must exist before the first trial ends: the durable history is one sample.
  ASSERT_TRUE(
      test::wait_until([&] { return mon.err().find("listening") != std::string::npos; }, 10.0))
      << mon.err();
  Process d({test::kDaemon, cfg, "--out", dir + "/out"}, dir + "/daemon.out", dir + "/daemon.err");
  const auto mst = mon.wait(60.0);
  ASSERT_TRUE(mst.exited && mst.code == 0) << test::describe(mst) << "\n" << mon.err();
  ASSERT_TRUE(log_has(d, "state Finished"));
  sigterm(d);

  const auto lines = test::json_lines(mon.out());
  const auto status = test::of_topic(lines, "akfilc/trial_status");
  ASSERT_EQ(status.size(), 2U * kTrials) << mon.out();
  for (const auto& j : lines) {
    EXPECT_TRUE(j.contains("received_ns") && j["received_ns"].is_number_integer()) << j;
    EXPECT_EQ(j.value("machine_id", ""), "gantry-sim") << j;
  }
  EXPECT_FALSE(test::of_topic(lines, "akfilc/state").empty()) << mon.out();
  EXPECT_FALSE(test::of_topic(lines, "akfilc/loop_stats").empty()) << mon.out();

  // Per axis: trials 0..5 in order, MAE as in trials.csv.
  const auto csv = test::trials_csv(dir + "/out/trials.csv");
  ASSERT_EQ(csv.size(), 2U * kTrials) << test::slurp(dir + "/out/trials.csv");
  std::map<std::string, std::vector<json>> by_axis;
  for (const auto& j : status) by_axis[j["axis"].get<std::string>()].push_back(j);
  ASSERT_EQ(by_axis.size(), 2U);
  for (const auto& [axis, v] : by_axis) {
    ASSERT_EQ(v.size(), static_cast<std::size_t>(kTrials)) << axis;
    for (int i = 0; i < kTrials; ++i) {
      const json& j = v[static_cast<std::size_t>(i)];
      EXPECT_EQ(j["trial"].get<long>(), i) << axis << ": " << j;
      const auto row = std::find_if(csv.begin(), csv.end(), [&](const test::CsvTrial& c) {
        return c.trial == i && c.axis == axis;
      });
      ASSERT_NE(row, csv.end()) << axis << " trial " << i;
      const double mae = j["mae"].get<double>();
      EXPECT_NEAR(mae, row->mae, 1e-8 * row->mae) << axis << " trial " << i;
      // On a busy machine a trial may lose too many samples to be learned from: the monitor
      // must say so as the daemon does, with no estimate then.
      EXPECT_EQ(j["learned"].get<bool>(), row->learned) << j;
      EXPECT_EQ(j["theta"].size(), j["theta_std"].size()) << j;
      EXPECT_EQ(j["theta"].empty(), !row->learned) << j;
      EXPECT_EQ(j["predictor_scores"].size(), row->learned ? 5U : 0U) << j;
    }
    // auto (the default) has scored its five candidates by the last trial learned from.
    const auto learned =
        std::find_if(v.rbegin(), v.rend(), [](const json& j) { return j["learned"].get<bool>(); });
    ASSERT_NE(learned, v.rend()) << axis;
    ASSERT_GE((*learned)["trial"].get<long>(), 3) << *learned;
    for (const auto& s : (*learned)["predictor_scores"])
      EXPECT_TRUE(s.is_number() && s.get<double>() > 0.0) << *learned;
    // Learning: the daemon's own numbers fall, and the monitor shows the same fall.
    const double first = v.front()["mae"].get<double>(), last = v.back()["mae"].get<double>();
    EXPECT_LT(last, 0.5 * first) << axis << ": MAE " << first << " -> " << last;
  }

  // Latency from the trial's last sample to the monitor: the learner's update and persisting the
  // state (the status is published after both), then the DDS thread and the network.
  std::vector<double> total_ms, daemon_ms, dds_ms;
  for (const auto& j : status) {
    const auto end = j["trial_end_ns"].get<std::int64_t>();
    const auto stamp = j["stamp_ns"].get<std::int64_t>();
    const auto rx = j["received_ns"].get<std::int64_t>();
    EXPECT_LE(end, stamp) << j;
    total_ms.push_back(static_cast<double>(rx - end) / 1e6);
    daemon_ms.push_back(static_cast<double>(stamp - end) / 1e6);
    dds_ms.push_back(static_cast<double>(rx - stamp) / 1e6);
  }
  const double p50 = quantile(total_ms, 0.5), mx = quantile(total_ms, 1.0);
  RecordProperty("latency_p50_ms", std::to_string(p50));
  RecordProperty("latency_max_ms", std::to_string(mx));
  std::printf(
      "trial end -> monitor over %zu statuses: p50 %.2f ms, max %.2f ms (trial end -> written: "
      "p50 %.2f max %.2f; written -> received: p50 %.3f max %.3f)\n",
      total_ms.size(), p50, mx, quantile(daemon_ms, 0.5), quantile(daemon_ms, 1.0),
      quantile(dds_ms, 0.5), quantile(dds_ms, 1.0));
  // What an operator would notice: a status arriving seconds after its trial.
  EXPECT_LT(mx, 1000.0);
  EXPECT_GE(quantile(total_ms, 0.0), 0.0);

  // The chart: one line per axis with every trial, labelled.
  const std::string s = test::slurp(svg);
  EXPECT_NE(s.find("<svg"), std::string::npos);
  EXPECT_EQ(test::count_of(s, "<polyline class=\"series\""), 2U) << s;
  EXPECT_EQ(test::count_of(s, "<circle"), 2U * kTrials) << s;
  EXPECT_NE(s.find(">gantry-sim X</text>"), std::string::npos) << s;
  EXPECT_NE(s.find(">gantry-sim Y</text>"), std::string::npos) << s;
  EXPECT_NE(s.find("MAE [m] (log scale)"), std::string::npos);
}

// (b) A monitor started after some trials gets the controller state, the last status of each
// axis and the loop statistics at once; SIGTERM then ends it with exit 0 and the plot written.
TEST(OpsMonitor, ALateMonitorGetsTheCurrentPictureAtOnce) {
  constexpr int kDomain = 102;
  const std::string dir = test::fresh_dir("ops_late");
  Process d({test::kDaemon, test::ops_config(dir, kDomain, 0)}, dir + "/daemon.out",
            dir + "/daemon.err");
  ASSERT_TRUE(trial_logged(d, 2));
  const long logged = test::last_trial(d.err());
  const std::int64_t spawned = test::realtime_now_ns();
  const std::string svg = dir + "/late.svg";
  Process mon(test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                           {"--json", "--plot", svg}),
              dir + "/monitor.out", dir + "/monitor.err");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  mon.signal(SIGTERM);
  const auto mst = mon.wait(5.0);
  ASSERT_TRUE(mst.exited && mst.code == 0) << test::describe(mst) << "\n" << mon.err();

  const auto lines = test::json_lines(mon.out());
  ASSERT_FALSE(lines.empty()) << mon.err();
  const auto first_of = [&](const std::string& topic, const std::string& axis) -> const json* {
    for (const auto& j : lines) {
      if (j.value("topic", "") == topic && (axis.empty() || j.value("axis", "") == axis)) return &j;
    }
    return nullptr;
  };
  const auto within_1s = [&](const json* j) {
    return j != nullptr && j->at("received_ns").get<std::int64_t>() - spawned < 1000000000LL;
  };
  const json* state = first_of("akfilc/state", "");
  ASSERT_NE(state, nullptr) << mon.out();
  EXPECT_TRUE(within_1s(state)) << *state;
  EXPECT_GE(state->at("trial").get<long>(), logged) << *state;
  EXPECT_EQ(state->at("trials_planned").get<long>(), -1) << *state;
  const json* loop = first_of("akfilc/loop_stats", "");
  ASSERT_NE(loop, nullptr) << mon.out();
  EXPECT_TRUE(within_1s(loop)) << *loop;
  EXPECT_GT(loop->at("since_start").at("cycles").get<long>(), 0) << *loop;
  for (const std::string axis : {"X", "Y"}) {
    const json* st = first_of("akfilc/trial_status", axis);
    ASSERT_NE(st, nullptr) << axis << "\n" << mon.out();
    EXPECT_TRUE(within_1s(st)) << *st;
    // The latest trial at the time, not an old one (the durable history is the last sample).
    EXPECT_GE(st->at("trial").get<long>(), logged) << *st;
    RecordProperty("late_status_" + axis + "_ms",
                   std::to_string((st->at("received_ns").get<std::int64_t>() - spawned) / 1000000));
  }
  const std::string s = test::slurp(svg);
  EXPECT_EQ(test::count_of(s, "<polyline class=\"series\""), 2U) << s;

  // --count: the two durable statuses (X and Y) arrive together and end the monitor at once.
  const auto counted =
      test::run_tool(test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                                  {"--json", "--count", "2", "--duration", "10"}),
                     dir, "count");
  ASSERT_TRUE(test::exited_with(counted, 0)) << test::describe(counted);
  EXPECT_LT(counted.seconds, 2.0);
  const auto two = test::of_topic(test::json_lines(counted.out), "akfilc/trial_status");
  ASSERT_EQ(two.size(), 2U) << counted.out;
  // X and Y of the same trial, unless a trial ended just then (statuses come per instance).
  if (two[0]["trial"] == two[1]["trial"]) {
    EXPECT_NE(two[0]["axis"], two[1]["axis"]);
  }
  for (const auto& j : two) EXPECT_GE(j["trial"].get<long>(), logged) << j;

  // `akf-ilc-monitor | head -n 1`: when the reader goes, the monitor ends (at its next write,
  // within the second of the next loop statistics), rather than running on unseen.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_addopen(&fa, 2, (dir + "/piped.err").c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> args =
      test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)), {"--plain"});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  char c = 0;
  while (read(fds[0], &c, 1) == 1 && c != '\n') {
  }
  close(fds[0]);  // what head does after its line
  int status = 0;
  const bool ended = test::wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 5.0);
  if (!ended) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  EXPECT_TRUE(ended) << "the monitor went on writing into a closed pipe";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  sigterm(d);
}

// (c) stop: accepted (exit 0), the daemon stops the drives and exits 0; the monitor sees Stopped.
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

  // (e) While trials run (until stopped): start is refused, and so is resume (nothing paused).
  auto r = ctl(kDomain, dir, "start_running", {"start", "3"});
  ASSERT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("rejected start 3: a run is in progress"), std::string::npos) << r.err;
  r = ctl(kDomain, dir, "resume_running", {"resume"});
  ASSERT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("rejected resume: not paused"), std::string::npos) << r.err;

  // pause: the trial in progress completes, then the daemon holds at home before the next.
  r = ctl(kDomain, dir, "pause", {"pause"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  // Held before trial P: P - 1 is the last to run.
  const long at_pause = paused_after(d, 1);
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
  r = ctl(kDomain, dir, "pause_again", {"pause"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_NE(r.out.find("already paused (state Paused)"), std::string::npos) << r.out;

  // resume: trials continue from the next one.
  r = ctl(kDomain, dir, "resume", {"resume"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  EXPECT_NE(r.out.find("resume accepted: resuming"), std::string::npos) << r.out;
  ASSERT_TRUE(trial_logged(d, at_pause + 1));

  // reset of learning is refused during a trial, accepted at home.
  r = ctl(kDomain, dir, "reset_running", {"reset-learning"});
  ASSERT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  EXPECT_NE(r.err.find("only at home"), std::string::npos) << r.err;
  r = ctl(kDomain, dir, "pause2", {"pause"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  ASSERT_GE(paused_after(d, 2), 0) << d.err();
  const std::size_t lines_before_reset = test::trial_lines(d.err()).size();
  r = ctl(kDomain, dir, "reset", {"reset-learning"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  ASSERT_TRUE(log_has(d, "learning reset: nominal models, trial 0"));
  ASSERT_TRUE(log_has(d, "state Idle (trial 0)"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(test::trial_lines(d.err()).size(), lines_before_reset) << "ran without a start";

  // start 2: trials 0 and 1 again, trial 0's error as in the first run (the nominal model and no
  // input again), then Finished; start 2 once more runs trials 2 and 3.
  r = ctl(kDomain, dir, "start2", {"start", "2"});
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
  r = ctl(kDomain, dir, "resume_finished", {"resume"});
  EXPECT_TRUE(test::exited_with(r, 1)) << test::describe(r);
  r = ctl(kDomain, dir, "start2b", {"start", "2"});
  ASSERT_TRUE(test::exited_with(r, 0)) << test::describe(r);
  ASSERT_TRUE(log_has(d, "state Finished", 30.0, 2));
  ASSERT_TRUE(lines_logged(d, lines_before_reset + 4));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  lines = test::trial_lines(d.err());
  ASSERT_EQ(lines.size(), lines_before_reset + 4) << d.err();
  EXPECT_EQ(lines.back().trial, 3);
  r = ctl(kDomain, dir, "stop", {"stop"});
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

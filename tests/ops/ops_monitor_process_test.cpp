// akf-ilc-monitor against the real akf-ilcd (label dds): what an operator sees. Each test has a
// DDS domain of its own (100 + an index; tests/ops only) on loopback.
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

namespace {

// Per axis: trials 0..trials-1 in order, each as the daemon's trials.csv has it, and learning.
void expect_statuses_as_trials_csv(const std::vector<json>& status,
                                   const std::vector<test::CsvTrial>& csv, int trials) {
  std::map<std::string, std::vector<json>> by_axis;
  for (const auto& j : status) by_axis[j["axis"].get<std::string>()].push_back(j);
  ASSERT_EQ(by_axis.size(), 2U);
  for (const auto& [axis, v] : by_axis) {
    ASSERT_EQ(v.size(), static_cast<std::size_t>(trials)) << axis;
    for (int i = 0; i < trials; ++i) {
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
}

// Latency from the trial's last sample to the monitor: the learner's update and persisting the
// state (the status is published after both), then the DDS thread and the network.
void expect_statuses_within_a_second(const std::vector<json>& status) {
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
  ::testing::Test::RecordProperty("latency_p50_ms", std::to_string(p50));
  ::testing::Test::RecordProperty("latency_max_ms", std::to_string(mx));
  std::printf(
      "trial end -> monitor over %zu statuses: p50 %.2f ms, max %.2f ms (trial end -> written: "
      "p50 %.2f max %.2f; written -> received: p50 %.3f max %.3f)\n",
      total_ms.size(), p50, mx, quantile(daemon_ms, 0.5), quantile(daemon_ms, 1.0),
      quantile(dds_ms, 0.5), quantile(dds_ms, 1.0));
  // What an operator would notice: a status arriving seconds after its trial.
  EXPECT_LT(mx, 1000.0);
  EXPECT_GE(quantile(total_ms, 0.0), 0.0);
}

// The chart: one line per axis with every trial, labelled.
void expect_chart_of_both_axes(const std::string& svg, int trials) {
  const std::string s = test::slurp(svg);
  EXPECT_NE(s.find("<svg"), std::string::npos);
  EXPECT_EQ(test::count_of(s, "<polyline class=\"series\""), 2U) << s;
  EXPECT_EQ(test::count_of(s, "<circle"), 2U * trials) << s;
  EXPECT_NE(s.find(">gantry-sim X</text>"), std::string::npos) << s;
  EXPECT_NE(s.find(">gantry-sim Y</text>"), std::string::npos) << s;
  EXPECT_NE(s.find("MAE [m] (log scale)"), std::string::npos);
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
  expect_statuses_as_trials_csv(status, csv, kTrials);
  expect_statuses_within_a_second(status);
  expect_chart_of_both_axes(svg, kTrials);
}

namespace {

// --count: the two durable statuses (X and Y) arrive together and end the monitor at once.
void expect_count_ends_at_once(const std::string& dir, int domain, long logged) {
  const auto counted =
      test::run_tool(test::concat(test::concat({test::kMonitor}, test::dds_args(domain)),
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
}

// `akf-ilc-monitor | head -n 1`: when the reader goes, the monitor ends (at its next write,
// within the second of the next loop statistics), rather than running on unseen.
void expect_monitor_ends_with_its_reader(const std::string& dir, int domain) {
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_addopen(&fa, 2, (dir + "/piped.err").c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> args =
      test::concat(test::concat({test::kMonitor}, test::dds_args(domain)), {"--plain"});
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
}

}  // namespace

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

  expect_count_ends_at_once(dir, kDomain, logged);
  expect_monitor_ends_with_its_reader(dir, kDomain);
  sigterm(d);
}

// (c) stop: accepted (exit 0), the daemon stops the drives and exits 0; the monitor sees Stopped.

// The real akf-ilcd as systemd would run it with Type=notify and WatchdogSec=200ms: the test
// binds the notification socket, passes NOTIFY_SOCKET and WATCHDOG_USEC, and reads what the
// daemon says during a 3-trial run of config/default.yaml (100 Hz, N = 200; DDS off): READY=1 once
// the drives are enabled and no ping before it, STATUS= per trial with the MAE the log prints,
// WATCHDOG=1 roughly every 100-200 ms while the loop runs, STOPPING=1 at the end, all from the
// daemon's own pid (NotifyAccess=main), and exit 0.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../daemon_process/process_harness.hpp"
#include "notify_socket.hpp"

using namespace akfilc;
using namespace std::chrono_literals;

namespace {

const std::string kDaemon = AKFILC_DAEMON_PATH;

std::string dump(const std::vector<test::NotifySocket::Message>& ms) {
  std::string s;
  const auto t0 = ms.empty() ? test::NotifySocket::Clock::time_point{} : ms.front().at;
  for (const auto& m : ms) {
    s += "  +" + std::to_string(static_cast<int>(test::seconds(m.at - t0) * 1e3)) + " ms  " +
         m.text + "\n";
  }
  return s;
}

// The pings between READY and STOPPING: every 100 ms at the least (half of WatchdogSec), and
// the main thread wakes every 100 ms, so 100-200 ms apart; counted loosely, as this machine's
// timing is noisy. A gap near WatchdogSec would get a real daemon killed; 1 s is the bound
// here so that a busy machine does not fail the test.
void expect_pings_while_running(const std::vector<test::NotifySocket::Message>& all,
                                std::size_t ready_at, std::size_t stopping_at,
                                const std::string& trace) {
  std::vector<test::NotifySocket::Clock::time_point> pings;
  for (std::size_t i = ready_at; i < stopping_at; ++i) {
    if (all[i].text == "WATCHDOG=1") pings.push_back(all[i].at);
  }
  const double running_s = test::seconds(all[stopping_at].at - all[ready_at].at);
  ::testing::Test::RecordProperty("pings", std::to_string(pings.size()));
  ::testing::Test::RecordProperty("ready_to_stopping_ms",
                                  std::to_string(static_cast<int>(running_s * 1e3)));
  ASSERT_GT(running_s, 5.0) << "3 trials of 2 s each ran in " << running_s << " s\n" << trace;
  EXPECT_GE(static_cast<double>(pings.size()), running_s / 0.4) << trace;
  EXPECT_LE(static_cast<double>(pings.size()), running_s / 0.1 + 2) << trace;
  double max_gap = test::seconds(pings.empty() ? 0s : pings.front() - all[ready_at].at);
  for (std::size_t i = 1; i < pings.size(); ++i)
    max_gap = std::max(max_gap, test::seconds(pings[i] - pings[i - 1]));
  EXPECT_LT(max_gap, 1.0) << trace;
}

// STATUS per trial, with the MAE the log line prints (the log has 3 digits, the status 2).
void expect_a_status_per_trial(const test::NotifySocket& sock, const std::string& log,
                               const std::string& trace) {
  static const std::regex status_re(
      R"(^STATUS=trial ([0-9]+): MAE X ([-+.0-9e]+) Y ([-+.0-9e]+)$)");
  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), 3U) << log;
  std::vector<long> status_trials;
  for (const auto& m : sock.matching("STATUS=trial ")) {
    std::smatch g;
    ASSERT_TRUE(std::regex_match(m.text, g, status_re)) << m.text;
    const long trial = std::stol(g[1].str());
    status_trials.push_back(trial);
    ASSERT_GE(trial, 0);
    ASSERT_LT(trial, 3);
    const auto& line = lines[static_cast<std::size_t>(trial)];
    ASSERT_EQ(line.mae.size(), 2U);
    for (std::size_t j = 0; j < 2; ++j) {
      const double v = std::stod(g[2 + static_cast<int>(j)].str());
      EXPECT_NEAR(v, line.mae[j], 0.06 * line.mae[j]) << m.text << " vs the log";
    }
  }
  EXPECT_EQ(status_trials, (std::vector<long>{0, 1, 2})) << trace;
}

}  // namespace

TEST(ServiceProcess, ReadyStatusWatchdogAndStoppingFromTheRealDaemon) {
  const std::string dir = test::fresh_dir("service_notify");
  // config/default.yaml as shipped, but without DDS: tests run in parallel and must not share a
  // DDS domain, and what is tested here is the systemd side alone.
  const std::string cfg = test::derived_config(
      dir, "akf-ilcd.yaml", "config/default.yaml",
      {{"\n  enabled: true", "\n  enabled: false"},
       {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")}});
  test::NotifySocket sock;
  std::unique_ptr<test::Process> d;
  {
    // The child gets the variables (posix_spawn passes environ); this process drops them again.
    test::NotifyEnvironment env(sock.path(), 200000);
    d = std::make_unique<test::Process>(
        std::vector<std::string>{kDaemon, cfg, "--trials", "3", "--state-dir", dir + "/state"},
        dir + "/run.out", dir + "/run.err");
  }
  ASSERT_TRUE(d->started());
  const pid_t pid = d->pid();
  const auto st = d->wait(120.0);
  const std::string log = d->err();
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  std::this_thread::sleep_for(100ms);  // the last datagrams reach the reader
  const auto all = sock.messages();
  ASSERT_FALSE(all.empty()) << "nothing arrived on NOTIFY_SOCKET\n" << log;
  const std::string trace = dump(all);

  // Every message is the daemon's own (systemd drops others under NotifyAccess=main).
  for (const auto& m : all) EXPECT_EQ(m.pid, pid) << m.text;
  std::size_t ready_at = all.size(), stopping_at = all.size();
  int readies = 0, stoppings = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].text == "READY=1" && readies++ == 0) ready_at = i;
    if (all[i].text == "STOPPING=1" && stoppings++ == 0) stopping_at = i;
  }
  ASSERT_EQ(readies, 1) << trace;
  ASSERT_EQ(stoppings, 1) << trace;
  ASSERT_LT(ready_at, stopping_at) << trace;
  // Nothing but STATUS before READY: systemd's watchdog starts at READY, and the bring-up is
  // timed by TimeoutStartSec instead.
  for (std::size_t i = 0; i < ready_at; ++i)
    EXPECT_EQ(all[i].text.rfind("STATUS=", 0), 0U) << "before READY: " << all[i].text;
  // Nothing but STATUS after STOPPING either: the watchdog is off once the stop has begun.
  for (std::size_t i = stopping_at + 1; i < all.size(); ++i)
    EXPECT_EQ(all[i].text.rfind("STATUS=", 0), 0U) << "after STOPPING: " << all[i].text;

  expect_pings_while_running(all, ready_at, stopping_at, trace);
  expect_a_status_per_trial(sock, log, trace);
  EXPECT_FALSE(sock.matching("STATUS=bringing the drives up").empty()) << trace;
  EXPECT_FALSE(sock.matching("STATUS=finished").empty()) << trace;
}

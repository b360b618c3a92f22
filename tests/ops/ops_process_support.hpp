#pragma once
// What the monitor and ctl process tests share: waiting on the daemon log, the ctl runner.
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

namespace akfilc::ops_process_test {

using namespace akfilc;
using nlohmann::json;
using test::Process;

inline double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

/// Waits until the daemon's log has `what` (or the timeout); the log on failure.
inline ::testing::AssertionResult log_has(Process& d, const std::string& what, double timeout_s = 30.0,
                                   std::size_t times = 1) {
  if (test::wait_until([&] { return test::count_of(d.err(), what) >= times; }, timeout_s, 0.01))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << what << "' (x" << times << ") not in the log"
                                       << (d.running() ? "" : " (the daemon has exited)") << ":\n"
                                       << d.err();
}

inline ::testing::AssertionResult trial_logged(Process& d, long trial, double timeout_s = 30.0) {
  if (test::wait_until([&] { return test::last_trial(d.err()) >= trial; }, timeout_s, 0.01))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "trial " << trial << " not reported:\n" << d.err();
}

/// Waits until the daemon's log has `n` trial lines. (Not "state Finished": the loop reaches
/// home before the learner has reported the last trial, so that line may come first.)
inline ::testing::AssertionResult lines_logged(Process& d, std::size_t n, double timeout_s = 30.0) {
  if (test::wait_until([&] { return test::trial_lines(d.err()).size() >= n; }, timeout_s, 0.01))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << n << " trial lines not reported:\n" << d.err();
}

/// Waits for the daemon's `nth` "state Paused (trial P)" and then for the report of trial P - 1
/// (it may follow the state line); returns P - 1, the last trial run before the hold, or -2.
inline long paused_after(Process& d, std::size_t nth) {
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
inline test::ToolRun ctl(int domain, const std::string& dir, const std::string& name,
                         const std::vector<std::string>& args) {
  return test::run_tool(test::concat(test::concat({test::kCtl}, test::dds_args(domain)), args), dir,
                        name);
}

/// Stops a daemon by SIGTERM; it must exit 0.
inline void sigterm(Process& d) {
  d.signal(SIGTERM);
  const auto st = d.wait(15.0);
  EXPECT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << d.err();
}

}  // namespace akfilc::ops_process_test

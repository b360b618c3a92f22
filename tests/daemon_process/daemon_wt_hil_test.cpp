// Over a real SocketCAN vcan0 (label hil, inside tools/vcan-vm): akf-ilcd with config/vcan.yaml
// and the within-trial correction on (learning.within_trial.mode: inverse) against
// akf-ilc-drive-sim on the paper scenario. The correction runs in the loop on each sample's
// live estimate; 20 trials converge as akf-ilc-sim's akf-auto-wt does, clearly below what
// `auto` alone reaches, and the loop's execution time is printed from LOOPSTATS.
#include <filesystem>
#include <regex>
#include <signal.h>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "hil_checks.hpp"
#include "process_harness.hpp"
#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;
using test::Process;

namespace {

const char* kInterface = "vcan0";
constexpr int kTrials = 20;

std::string loopstats_field(const std::string& out, const std::string& key) {
  const std::regex re("LOOPSTATS .*\\b" + key + "=([-+.0-9eE]+)");
  std::smatch m;
  return std::regex_search(out, m, re) ? m[1].str() : "?";
}

}  // namespace

TEST(WithinTrialOverVcan, TwentyTrialsWithTheCorrectionConvergeAsTheOfflineRun) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  const std::string dir = test::fresh_dir("hil-wt");
  const std::string cfg = test::derived_config(
      dir, "vcan-wt.yaml", "config/vcan.yaml",
      {{"state_dir: out/state-vcan", "state_dir: " + dir + "/state"},
       {"trials: 50", "trials: " + std::to_string(kTrials)},
       {"  min_update_fraction: 0.25\n",
        "  min_update_fraction: 0.25\n  within_trial: {mode: inverse}\n"},
       {"  enabled: true\n", "  enabled: false\n"},
       {"cpu: -1 ", "cpu: 0 "}});  // beside the drives on vCPU 0, as the other HIL tests
  Process sim({"chrt", "-f", "79", "taskset", "-c", "0", AKFILC_DRIVE_SIM_PATH,
               test::source_path("config/drive-sim.yaml"), "--interface", kInterface},
              dir + "/drive-sim.out", "");
  ASSERT_TRUE(sim.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(sim.running()) << sim.out();
  Process d({AKFILC_DAEMON_PATH, cfg, "--loopstats"}, dir + "/akf-ilcd.out", dir + "/akf-ilcd.log");
  const auto st = d.wait(240.0);
  const std::string log = d.err();
  sim.signal(SIGTERM);
  sim.wait(10.0);
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  std::printf("loop with the correction: exec_avg_us %s, exec_max_us %s, p99_us %s\n",
              loopstats_field(d.out(), "exec_avg_us").c_str(),
              loopstats_field(d.out(), "exec_max_us").c_str(),
              loopstats_field(d.out(), "p99_us").c_str());

  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTrials)) << log;
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto_wt);
  const MethodRun plain = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const auto c = test::compare_with_offline(lines, offline, j, 5);
    ASSERT_GT(c.trials, 0) << "axis " << j;
    std::printf("axis %zu: mean MAE of the last 5 trials over vcan %.3e, offline %.3e (%.3f)\n", j,
                c.daemon, c.offline, c.daemon / c.offline);
    EXPECT_LT(c.daemon, 1.2 * c.offline) << "axis " << j;
    EXPECT_LT(c.daemon, 0.6 * plain.steady_mae(static_cast<int>(j), kTrials - 5))
        << "axis " << j << ": the correction pays over vcan too";
  }
}

// Over a real SocketCAN vcan0 (label hil, inside tools/vcan-vm): akf-ilcd with config/vcan.yaml's
// axes given the second-order models of config/scenarios/second-order.yaml (two real poles each,
// na = nb = 2), against akf-ilc-drive-sim on that scenario: 20 trials converge as akf-ilc-sim's
// run of the same scenario does.
#include <filesystem>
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
const char* kScenario = "config/scenarios/second-order.yaml";

std::string second_order_daemon_config(const std::string& dir) {
  const std::string order1 = "\n      na: 1\n      nb: 1\n";
  const std::string order2 = "\n      na: 2\n      nb: 2\n";
  return test::derived_config(
      dir, "vcan-second-order.yaml", "config/vcan.yaml",
      {{"state_dir: out/state-vcan", "state_dir: " + dir + "/state"},
       {"trials: 50", "trials: " + std::to_string(kTrials)},
       {"numerator: [0.000691]        # Gx(z) = 0.000691 / (z - 0.9324)",
        "numerator: [1.6e-4, 1.164e-4]"},
       {"denominator: [1, -0.9324]" + order1, "denominator: [1, -1.5324, 0.55944]" + order2},
       {"numerator: [0.000980]        # Gy(z) = 0.000980 / (z - 0.9608)",
        "numerator: [1.7e-4, 1.24e-4]"},
       {"denominator: [1, -0.9608]" + order1, "denominator: [1, -1.6608, 0.67256]" + order2},
       {"  enabled: true\n", "  enabled: false\n"},
       {"cpu: -1 ", "cpu: 0 "}});  // beside the drives on vCPU 0, as the other HIL tests
}

}  // namespace

TEST(SecondOrderOverVcan, TwentyTrialsConvergeAsTheOfflineRun) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  const std::string dir = test::fresh_dir("hil-second-order");
  const std::string drives = test::derived_config(
      dir, "drive-sim-second-order.yaml", "config/drive-sim.yaml",
      {{"scenario: scenarios/paper.yaml", "scenario: " + test::source_path(kScenario)}});
  Process sim({"chrt", "-f", "79", "taskset", "-c", "0", AKFILC_DRIVE_SIM_PATH, drives,
               "--interface", kInterface},
              dir + "/drive-sim.out", "");
  ASSERT_TRUE(sim.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(sim.running()) << sim.out();
  Process d({AKFILC_DAEMON_PATH, second_order_daemon_config(dir)}, dir + "/akf-ilcd.out",
            dir + "/akf-ilcd.log");
  const auto st = d.wait(240.0);
  const std::string log = d.err();
  sim.signal(SIGTERM);
  sim.wait(10.0);
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;

  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTrials)) << log;
  Scenario s = load_scenario(test::source_path(kScenario));
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const auto c = test::compare_with_offline(lines, offline, j, 5);
    ASSERT_GT(c.trials, 0) << "axis " << j;
    std::printf("axis %zu: mean MAE of the last 5 trials over vcan %.3e, offline %.3e (%.3f)\n", j,
                c.daemon, c.offline, c.daemon / c.offline);
    EXPECT_LT(c.daemon, 1.2 * c.offline) << "axis " << j;
    EXPECT_GT(c.daemon, c.offline / 1.2) << "axis " << j;
    EXPECT_LT(c.daemon, 0.05 * lines.front().mae[j]) << "axis " << j << ": learned";
  }
}

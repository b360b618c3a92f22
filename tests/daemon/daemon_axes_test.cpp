// Six axes at 1 kHz in-process (config/scenarios/gantry-6axis.yaml: a dual-drive X, Y, Z and two
// rotary axes): every node is brought up and driven, and every axis learns as akf-ilc-sim's run
// of the same scenario does.
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "daemon_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;
namespace co = can::canopen;

namespace {

const std::string kScenario =
    std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/gantry-6axis.yaml";
const std::string kReference =
    std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/gantry-6axis.csv";
const char* const kAxes[] = {"X1", "X2", "Y", "Z", "A", "B"};

daemon::DaemonConfig six_axis_config(const std::string& dir, int trials) {
  std::ostringstream y;
  y << "machine_id: gantry6\naxes:\n";
  for (int j = 0; j < 6; ++j) y << "  - {name: " << kAxes[j] << ", node: " << j + 1 << "}\n";
  y << "bus: {backend: simulated, scenario: " << kScenario << "}\n"
    << "trial: {samples: 500, period: 0.001, reference: " << kReference << "}\n";
  return test::written_config(dir, "six.yaml", y.str(), trials);
}

}  // namespace

TEST(DaemonSixAxes, DrivesEveryNodeAndLearnsAsTheOfflineRun) {
  constexpr int kTrials = 20;
  const auto cfg = six_axis_config(test::fresh_dir("d_six"), kTrials);
  ASSERT_EQ(cfg.axes.size(), 6U);
  EXPECT_EQ(cfg.trial.period, 0.001);
  test::Harness h(cfg, nullptr);
  const auto reports = h.run(120.0);
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(kTrials))
      << daemon::to_string(h.ctl().fault_reason());

  // Each node got its commands and answered every SYNC of every trial (N + 1 replies a trial).
  std::map<unsigned, std::size_t> rpdos, tpdos;
  for (const can::Frame& f : h.frames()) {
    const co::DecodeResult r = co::decode(f);
    if (const auto* p = r.get<co::Rpdo1>()) ++rpdos[p->node.value()];
    if (const auto* t = r.get<co::Tpdo1>()) ++tpdos[t->node.value()];
  }
  for (unsigned node = 1; node <= 6; ++node) {
    EXPECT_GE(rpdos[node], static_cast<std::size_t>(kTrials) * 500) << "node " << node;
    EXPECT_GE(tpdos[node], static_cast<std::size_t>(kTrials) * 501) << "node " << node;
  }

  Scenario s = load_scenario(kScenario);
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 6; ++j) {
    const double daemon_mae = test::mean_mae(reports, j, 10);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 10);
    std::printf("axis %s: mean MAE of trials 10-19 %.3e, akf-ilc-sim %.3e (ratio %.3f)\n", kAxes[j],
                daemon_mae, offline_mae, daemon_mae / offline_mae);
    EXPECT_LT(daemon_mae, 1.2 * offline_mae) << kAxes[j];
    EXPECT_GT(daemon_mae, offline_mae / 1.2) << kAxes[j];
    EXPECT_LT(daemon_mae, 0.01 * reports[0].mae[j]) << kAxes[j] << ": learned from trial 0's";
  }
  for (const auto& r : reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
}

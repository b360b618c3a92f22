// A second-order machine in-process (config/scenarios/second-order.yaml: two real poles per axis,
// under the paper's wear, pole wander and drift): the daemon learns as akf-ilc-sim's run of the
// same scenario does, and its auto reaches the response trend as the offline run's does.
#include <algorithm>

#include <gtest/gtest.h>

#include "daemon_harness.hpp"
#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {

const std::string kScenario =
    std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/second-order.yaml";

// No model: each axis takes the scenario's nominal model (na = nb = 2).
daemon::DaemonConfig second_order_config(const std::string& dir, int trials) {
  return test::written_config(dir, "second-order.yaml",
                              "machine_id: second-order\naxes:\n  - {name: X, node: 1}\n"
                              "  - {name: Y, node: 2}\nbus: {backend: simulated, scenario: " +
                                  kScenario +
                                  "}\ntrial: {samples: 200, period: 0.001, reference: paper}\n",
                              trials);
}

}  // namespace

TEST(DaemonSecondOrder, LearnsAsTheOfflineRunWithTheResponseTrend) {
  constexpr int kTrials = 30;
  const auto cfg = second_order_config(test::fresh_dir("d_second_order"), kTrials);
  ASSERT_EQ(cfg.axes.size(), 2U);
  test::Harness h(cfg, nullptr);
  const auto reports = h.run(120.0);
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(kTrials))
      << daemon::to_string(h.ctl().fault_reason());

  Scenario s = load_scenario(kScenario);
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const double daemon_mae = test::mean_mae(reports, j, 20);
    const double offline_mae = offline.steady_mae(static_cast<int>(j), 20);
    std::printf("axis %zu: mean MAE of trials 20-29 %.3e, akf-ilc-sim %.3e (ratio %.3f)\n", j,
                daemon_mae, offline_mae, daemon_mae / offline_mae);
    EXPECT_LT(daemon_mae, 1.2 * offline_mae) << "axis " << j;
    EXPECT_GT(daemon_mae, offline_mae / 1.2) << "axis " << j;
  }
  // Y is the axis whose poles the parameter trend cannot extrapolate.
  const auto uses_response = [](const std::string& p) { return p == "auto(trend:response)"; };
  const auto& last = reports.back().predictor;
  ASSERT_EQ(last.size(), 2U);
  EXPECT_TRUE(uses_response(last[1])) << last[1];
  EXPECT_TRUE(uses_response(offline.trials.back()[1].predictor));
  for (const auto& r : reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
}

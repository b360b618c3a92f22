// The accuracy bars of the algorithm-core issue, from spec section 8: 50 trials, steady state =
// mean MAE of trials 30-49, deterministic seeds.
#include <gtest/gtest.h>

#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {
struct Table {
  double pid[2], norm[2], hold[2], trend[2], automatic[2];
};
Table run_all(const std::string& name, std::uint64_t seed) {
  Scenario s =
      load_scenario(std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
  s.seed = seed;
  Table t{};
  const int from = s.steady_from();
  EXPECT_EQ(from, 30);
  const auto fill = [&](Method m, double* out) {
    const MethodRun r = run_method(s, m);
    EXPECT_FALSE(r.diverged) << to_string(m) << ": " << r.diverged_reason;
    for (int j = 0; j < 2; ++j) out[j] = r.steady_mae(j, from);
  };
  fill(Method::pid, t.pid);
  fill(Method::norm_ilc, t.norm);
  fill(Method::akf_hold, t.hold);
  fill(Method::akf_trend, t.trend);
  fill(Method::akf_auto, t.automatic);
  return t;
}
}  // namespace

class Accuracy : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(Accuracy, PaperScenario) {
  const Table t = run_all("paper", GetParam());
  EXPECT_LE(t.automatic[0], 8e-5);
  EXPECT_LE(t.automatic[1], 3e-5);
  EXPECT_LE(t.automatic[0] * 20, t.norm[0])
      << "AKF-ILC auto must be >= 20x better than norm-optimal ILC on X";
  // The product bar: at least as good as the better of hold and trend (1 % slack for noise).
  for (int j = 0; j < 2; ++j)
    EXPECT_LE(t.automatic[j], 1.01 * std::min(t.hold[j], t.trend[j])) << "axis " << j;
  // The paper's ordering: PID >> norm-optimal ILC > hold.
  for (int j = 0; j < 2; ++j) {
    EXPECT_GT(t.pid[j], 10 * t.norm[j]);
    EXPECT_LT(t.hold[j], t.norm[j]);
  }
}

TEST_P(Accuracy, RepetitiveScenario) {
  const Table t = run_all("repetitive", GetParam());
  for (int j = 0; j < 2; ++j) {
    EXPECT_LE(t.automatic[j], 1.2 * t.norm[j]) << "axis " << j;
    EXPECT_LE(t.automatic[j], 1.01 * std::min(t.hold[j], t.trend[j])) << "axis " << j;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, Accuracy, ::testing::Values(1, 2, 3));

TEST(Experiment, PidDoesNotLearnOnARepetitivePlant) {
  const Scenario s = builtin_scenario("repetitive");
  const MethodRun pid = run_method(s, Method::pid);
  const MethodRun ilc = run_method(s, Method::norm_ilc);
  for (int j = 0; j < 2; ++j) {
    const double first = pid.trials[1][j].mae;
    const double last = pid.trials[49][j].mae;
    EXPECT_NEAR(last / first, 1.0, 0.02) << "PID must not improve from trial to trial";
    EXPECT_LT(ilc.trials[49][j].mae, 0.01 * ilc.trials[0][j].mae) << "ILC must";
  }
}

TEST(Experiment, EveryMethodSeesTheSameNoise) {
  // Same seed, same trial: PID's measured output of a trial does not depend on what ran before.
  Scenario s = builtin_scenario("paper");
  s.trials = 3;
  const MethodRun a = run_method(s, Method::pid);
  const MethodRun b = run_method(s, Method::pid);
  EXPECT_EQ(a.final_trace[0].y, b.final_trace[0].y);
  s.seed = 99;
  const MethodRun c = run_method(s, Method::pid);
  EXPECT_NE(a.final_trace[0].y, c.final_trace[0].y);
}

TEST(Experiment, BuiltInAndShippedScenariosAgree) {
  for (const char* name : {"paper", "repetitive"}) {
    const Scenario file =
        load_scenario(std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
    const Scenario builtin = builtin_scenario(name);
    const MethodRun a = run_method(file, Method::akf_auto);
    const MethodRun b = run_method(builtin, Method::akf_auto);
    EXPECT_EQ(a.steady_mae(0, 30), b.steady_mae(0, 30)) << name;
    EXPECT_EQ(a.steady_mae(1, 30), b.steady_mae(1, 30)) << name;
  }
}

TEST(Experiment, DenseAndRiccatiGiveTheSameRun) {
  Scenario s = builtin_scenario("paper");
  s.trials = 10;
  const MethodRun r = run_method(s, Method::akf_auto);
  s.solver = SolverKind::dense;
  const MethodRun d = run_method(s, Method::akf_auto);
  for (int j = 0; j < 2; ++j)
    EXPECT_NEAR(r.trials[9][j].mae, d.trials[9][j].mae, 1e-6 * r.trials[9][j].mae);
}

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include <akfilc/experiment/runner.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

TEST(Contraction, SmallestSingularValueMatchesSvd) {
  for (auto m :
       {ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0, 1, 1),
        ArxModel::from_transfer_function(TransferFunction({0.002, 0.001}, {1.0, -1.5, 0.56}), 0, 2,
                                         2)}) {
    for (int n : {50, 200}) {
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(lifted_matrix(m, n));
      const double exact = svd.singularValues().minCoeff();
      // Lanczos on a clustered spectrum: good to 0.2 % in 30 steps, enough for a diagnostic.
      EXPECT_NEAR(smallest_singular_value(m, n), exact, 2e-3 * exact) << "N=" << n;
    }
  }
}

TEST(Contraction, PaperAxesMatchTheSpecAndStayBelowOne) {
  // Spec section 7 measured 0.89 (X) and 0.80 (Y) on the paper scenario.
  const Scenario s = builtin_scenario("paper");
  const double x = contraction_factor(s.axes[0].nominal, s.weights, 200);
  const double y = contraction_factor(s.axes[1].nominal, s.weights, 200);
  EXPECT_NEAR(x, 0.89, 0.01);
  EXPECT_NEAR(y, 0.80, 0.01);
}

TEST(DivergenceGuard, IgnoresNoiseAndFiresOnGrowth) {
  DivergenceGuard g;
  g.set_idle_error(1.0);
  for (double e : {1.0, 0.01, 1e-4, 2e-4, 5e-4, 1e-4, 3e-4}) EXPECT_FALSE(g.observe(e));
  EXPECT_FALSE(g.monotonic());
  EXPECT_FALSE(g.observe(1e-4));
  EXPECT_TRUE(g.monotonic());
  // Doubling from a converged error: rule (b) fires once the streak passes 8x and the error
  // stands 100x over the median of the last 10 trials: within about 8 doublings, not before 4.
  double e = 1e-4;
  int doublings = 0;
  bool fired = false;
  while (!fired && doublings < 20) {
    e *= 2.0;
    ++doublings;
    fired = g.observe(e);
  }
  EXPECT_TRUE(fired);
  EXPECT_GE(doublings, 4);
  EXPECT_LE(doublings, 10);
  EXPECT_NE(g.reason().find("grew"), std::string::npos);
  DivergenceGuard worse;
  worse.set_idle_error(1.0);
  EXPECT_FALSE(worse.observe(1.0));
  EXPECT_TRUE(worse.observe(1.6));  // rule (a): worse than doing nothing
  DivergenceGuard off(DivergenceConfig{false, 1.5, 8, 100});
  off.set_idle_error(1.0);
  EXPECT_FALSE(off.observe(100.0));
}

namespace {
double max_error(const MethodRun& run) {
  double m = 0;
  for (const auto& t : run.trials) {
    for (const auto& a : t) m = std::max(m, a.max_abs);
  }
  return m;
}
}  // namespace

TEST(DivergenceGuard, StopsAModelWithTheWrongSignOrTenfoldTooSmallGain) {
  for (double factor : {-1.0, 0.1}) {
    for (Method method : {Method::norm_ilc, Method::akf_auto}) {
      Scenario s = builtin_scenario("paper");
      for (auto& a : s.axes) a.nominal.b[0] *= factor;
      const MethodRun run = run_method(s, method);
      EXPECT_TRUE(run.diverged) << "factor " << factor << " " << to_string(method);
      // It stops after the first trial that is worse than doing nothing: no second bad trial,
      // and the error stays of the order of a trial with no input (0.2 m on X).
      EXPECT_LE(run.diverged_trial, 2) << run.diverged_reason;
      EXPECT_LT(max_error(run), 5 * 0.2) << run.diverged_reason;
      s.divergence.enabled = false;
      const MethodRun unguarded = run_method(s, method);
      if (method == Method::norm_ilc) {
        // Without the guard the fixed wrong model grows the error without bound.
        EXPECT_GT(max_error(unguarded), 100 * max_error(run));
      } else {
        // The adaptive filter re-identifies the axis from the bad trial and recovers; the guard
        // still stops it, since a trial worse than doing nothing is a safety event on a machine.
        EXPECT_LT(unguarded.trials.back()[0].mae, 1e-4) << "factor " << factor;
      }
    }
  }
}

TEST(DivergenceGuard, DoesNotFireOnThePaperOrRepetitiveScenarios) {
  for (const char* name : {"paper", "repetitive"}) {
    for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
      Scenario s = builtin_scenario(name);
      s.seed = seed;
      for (Method m : {Method::norm_ilc, Method::akf_hold, Method::akf_trend, Method::akf_auto,
                       Method::oracle}) {
        const MethodRun run = run_method(s, m);
        EXPECT_FALSE(run.diverged)
            << name << " seed " << seed << " " << to_string(m) << ": " << run.diverged_reason;
        EXPECT_EQ(run.trials.size(), 50U);
      }
    }
  }
}

// The within-trial correction as a user of akf-ilc-sim sees it (spec section 9, issue 11's
// acceptance at seed 1): better than auto on the paper's axes, no worse where nothing changes,
// near the true-model law on a random walk and on second-order axes, and kept off, or backed off
// by its guard, where it would diverge.
#include <string>

#include <gtest/gtest.h>

#include <akfilc/experiment/runner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {

Scenario scenario(const std::string& name) {
  return load_scenario(std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
}

}  // namespace

TEST(WithinTrialExperiment, TheCorrectionBeatsAutoOnThePaperScenario) {
  // What a user of akf-ilc-sim sees (seed 1, 30 trials; the acceptance at 50 trials is
  // 1.5e-5 / 1.0e-5, measured 8.8e-6 / 6.3e-6): without the correction, or with a wrong one,
  // the steady error stays at auto's 6e-5 / 2e-5.
  Scenario s = builtin_scenario("paper");
  s.trials = 30;
  const MethodRun plain = run_method(s, Method::akf_auto);
  const MethodRun wt = run_method(s, Method::akf_auto_wt);
  for (int axis = 0; axis < 2; ++axis) {
    EXPECT_LT(wt.steady_mae(axis, 20), 0.6 * plain.steady_mae(axis, 20)) << "axis " << axis;
  }
  EXPECT_LT(wt.steady_mae(0, 20), 1.5e-5);
  EXPECT_LT(wt.steady_mae(1, 20), 1.0e-5);
  EXPECT_GT(wt.trials.back()[0].wt_active, 100);
  EXPECT_DOUBLE_EQ(wt.trials.front()[0].wt_gain, 0.0);  // off in trial 0
}

TEST(WithinTrialExperiment, NoWorseWhereNothingChangesAndNearTheTrueModelsWhereTheAxesMove) {
  // Seed 1, 50 trials, steady state over trials 30-49 (measured: repetitive 0.67x / 0.60x of
  // auto; the random walk 0.57x / 0.89x of the true-model law, second-order 0.34x / 0.60x).
  const Scenario repetitive = scenario("repetitive");
  const MethodRun plain = run_method(repetitive, Method::akf_auto);
  const MethodRun wt = run_method(repetitive, Method::akf_auto_wt);
  for (const std::string name : {"within-trial/random-walk-first-order", "second-order"}) {
    const Scenario s = scenario(name);
    const MethodRun corrected = run_method(s, Method::akf_auto_wt);
    const MethodRun oracle = run_method(s, Method::oracle);
    for (int axis = 0; axis < 2; ++axis) {
      EXPECT_LE(corrected.steady_mae(axis, 30), 1.5 * oracle.steady_mae(axis, 30))
          << name << " axis " << axis;
    }
  }
  for (int axis = 0; axis < 2; ++axis) {
    EXPECT_LE(wt.steady_mae(axis, 30), plain.steady_mae(axis, 30)) << "axis " << axis;
  }
}

TEST(WithinTrialGuard, TheStructureCheckKeepsItOffWhereItWouldDivergeAndTheGuardBacksOffBehind) {
  // config/scenarios/within-trial/delay.yaml: a one-sample input delay no model has. The one-step
  // inverse then fights the plant inside the trial and, learned from, grows 1.15-1.2x per trial.
  Scenario s =
      load_scenario(std::string(AKFILC_SOURCE_DIR) + "/config/scenarios/within-trial/delay.yaml");
  s.trials = 40;
  const MethodRun plain = run_method(s, Method::akf_auto);
  const MethodRun checked = run_method(s, Method::akf_auto_wt);
  ASSERT_FALSE(plain.diverged);
  // Trial 1's data do not fit the first-order model: the correction never runs, and every trial
  // is the uncorrected run's.
  for (std::size_t i = 0; i < plain.trials.size(); ++i) {
    for (std::size_t axis = 0; axis < 2; ++axis) {
      EXPECT_DOUBLE_EQ(checked.trials[i][axis].mae, plain.trials[i][axis].mae) << "trial " << i;
      EXPECT_DOUBLE_EQ(checked.trials[i][axis].wt_gain, 0.0);
      if (i > 0) {
        EXPECT_GT(checked.trials[i][axis].wt_structure, s.axes[axis].within_trial.structure_limit);
      }
    }
  }
  // With the check told to accept any structure, the guard behind it backs off: the correction
  // costs at most a quarter of the uncorrected error.
  for (auto& a : s.axes) a.within_trial.structure_limit = 2.0;
  const MethodRun guarded = run_method(s, Method::akf_auto_wt);
  EXPECT_FALSE(guarded.diverged) << guarded.diverged_reason;
  for (int axis = 0; axis < 2; ++axis) {
    EXPECT_LT(guarded.steady_mae(axis, 25), 1.25 * plain.steady_mae(axis, 25)) << "axis " << axis;
    EXPECT_GT(guarded.trials.back()[static_cast<std::size_t>(axis)].wt_backoffs, 0);
  }
  // The same correction without its guard between trials (limits nothing reaches): X grows
  // trial after trial.
  for (auto& a : s.axes) {
    a.within_trial.residual_limit = a.within_trial.cut_error = 1e300;
    a.within_trial.error_growth = 1e300;
    a.within_trial.clip = 1e9;  // never at its clip: the in-trial guard's last test
  }
  const MethodRun unguarded = run_method(s, Method::akf_auto_wt);
  EXPECT_TRUE(unguarded.diverged || unguarded.steady_mae(0, 25) > 3.0 * plain.steady_mae(0, 25))
      << unguarded.steady_mae(0, 25) << " vs " << plain.steady_mae(0, 25);
}

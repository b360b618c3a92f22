// The trial-learning step shared by the daemon and the experiment (learning/trial_learning.hpp)
// and the typed filter snapshot it learns from.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/learning/trial_learning.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {

struct Trial {
  Eigen::VectorXd r, y, yf, u;
  FilterSnapshot end;
};

/// One trial of the paper's X axis with the learner's input, the filters alongside.
Trial run_trial(const Scenario& s, AxisLearner& learner, AxisEstimator& est, AxisPlant& plant,
                int i) {
  Trial t;
  const int N = s.samples;
  t.r = s.reference.table().col(0);
  t.y.resize(N + 1);
  t.yf.resize(N + 1);
  t.u = learner.input();
  t.y(0) = plant.begin_trial(i).measured;
  t.yf(0) = t.y(0);
  est.begin_trial(learner.prior(), t.y(0));
  for (int k = 0; k < N; ++k) {
    t.y(k + 1) = plant.step(t.u(k)).measured;
    t.yf(k + 1) = est.step(t.u(k), t.y(k + 1));
  }
  est.save(t.end);
  return t;
}

struct Fixture {
  Scenario s = builtin_scenario("paper");
  AxisLearner learner{s.axes[0].nominal, s.axes[0].plant.x0, s.reference.tracked(0), {}};
  AxisEstimator est{s.axes[0].nominal, s.axes[0].plant.x0, s.filter, s.state_filter};
  AxisPlant plant{s.axes[0].plant, 1, 0};
};

}  // namespace

TEST(TrialError, CountsOnlyTheValidSamples) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(5);
  Eigen::VectorXd y(5);
  y << 0.0, 1.0, -2.0, 100.0, 3.0;  // k = 3 rejected
  const std::vector<std::uint8_t> valid{1, 1, 1, 0, 1};
  int n = 0;
  const ErrorStats e = trial_error(r, y, valid.data(), &n);
  EXPECT_EQ(n, 3);
  EXPECT_DOUBLE_EQ(e.mae, 2.0);
  EXPECT_DOUBLE_EQ(e.max_abs, 3.0);
  EXPECT_DOUBLE_EQ(e.rms, std::sqrt(14.0 / 3.0));
  const std::vector<std::uint8_t> none{1, 0, 0, 0, 0};
  EXPECT_TRUE(std::isnan(trial_error(r, y, none.data(), &n).mae));
  EXPECT_EQ(n, 0);
}

TEST(TrialLearning, MatchesTheLearnerCalledByHand) {
  Fixture a;
  Fixture b;
  for (int i = 0; i < 4; ++i) {
    const Trial ta = run_trial(a.s, a.learner, a.est, a.plant, i);
    const Trial tb = run_trial(b.s, b.learner, b.est, b.plant, i);
    const TrialLearning step =
        learn_trial(a.learner, {ta.r, ta.y, ta.yf, nullptr, ta.u, ta.end, true}, {});
    std::optional<TrialEstimate> est;
    if (tb.end.updates >= 0.25 * b.s.samples) est = b.est.estimate();
    const LearnOutcome by_hand =
        b.learner.learn(tb.r.tail(b.s.samples) - tb.y.tail(b.s.samples), est);
    ASSERT_TRUE(step.learned);
    EXPECT_EQ(step.outcome.error.norm, by_hand.error.norm) << "trial " << i;
    EXPECT_EQ(a.learner.input(), b.learner.input()) << "trial " << i;
  }
}

TEST(TrialLearning, ATrialNotLearnableKeepsTheInputAndReportsItsError) {
  Fixture f;
  const Trial t0 = run_trial(f.s, f.learner, f.est, f.plant, 0);
  learn_trial(f.learner, {t0.r, t0.y, t0.yf, nullptr, t0.u, t0.end, true}, {});
  const Eigen::VectorXd planned = f.learner.input();
  const Trial t1 = run_trial(f.s, f.learner, f.est, f.plant, 1);
  const TrialLearning step =
      learn_trial(f.learner, {t1.r, t1.y, t1.yf, nullptr, t1.u, t1.end, false}, {});
  EXPECT_FALSE(step.learned);
  EXPECT_GT(step.error.mae, 0.0);
  EXPECT_EQ(f.learner.input(), planned);
}

TEST(TrialLearning, LearnsFromTheInputAppliedNotThePlannedOne) {
  Fixture a;
  Fixture b;
  const Trial t = run_trial(a.s, a.learner, a.est, a.plant, 0);
  learn_trial(a.learner, {t.r, t.y, t.yf, nullptr, t.u, t.end, true}, {});
  learn_trial(b.learner, {t.r, t.y, t.yf, nullptr, t.u, t.end, true}, {});
  ASSERT_EQ(a.learner.input(), b.learner.input());
  Eigen::VectorXd clamped = t.u;
  clamped(10) += 1.0;  // what a saturation would have sent instead
  learn_trial(a.learner, {t.r, t.y, t.yf, nullptr, t.u, t.end, true}, {});
  learn_trial(b.learner, {t.r, t.y, t.yf, nullptr, clamped, t.end, true}, {});
  EXPECT_NEAR(b.learner.input()(10) - a.learner.input()(10), 1.0, 1e-12);
}

TEST(TrialLearning, ALostSampleIsBridgedNotZeroed) {
  Fixture a;
  Fixture b;
  const Trial t = run_trial(a.s, a.learner, a.est, a.plant, 0);
  std::vector<std::uint8_t> valid(static_cast<std::size_t>(a.s.samples) + 1, 1);
  valid[73] = 0;
  Eigen::VectorXd y_lost = t.y;
  y_lost(73) = t.y(72);  // held in the record, as the loop does
  learn_trial(a.learner, {t.r, t.y, t.yf, nullptr, t.u, t.end, true}, {});
  learn_trial(b.learner, {t.r, y_lost, t.yf, valid.data(), t.u, t.end, true}, {});
  // The bridge is a straight line between neighbours of a smooth error: the input barely moves.
  const double moved = (a.learner.input() - b.learner.input()).cwiseAbs().maxCoeff();
  EXPECT_LT(moved, 0.05 * a.learner.input().cwiseAbs().maxCoeff());
}

TEST(FilterSnapshot, RestoresTheFiltersAndPersistsTheRawLayout) {
  Fixture f;
  const Trial t = run_trial(f.s, f.learner, f.est, f.plant, 0);
  learn_trial(f.learner, {t.r, t.y, t.yf, nullptr, t.u, t.end, true}, {});
  const Trial t1 = run_trial(f.s, f.learner, f.est, f.plant, 1);
  std::vector<double> raw(static_cast<std::size_t>(f.est.parameter_filter().state_size()));
  f.est.parameter_filter().write_state(raw.data());
  EXPECT_EQ(t1.end.parameter_state(), raw);
  EXPECT_EQ(t1.end.model().b[0], f.est.model().b[0]);
  EXPECT_EQ(t1.end.estimate().covariance, f.est.estimate().covariance);
  EXPECT_GT(t1.end.theta_std(1), 0.0);

  FilterSnapshot restored;
  restored.na = t1.end.na;
  restored.nb = t1.end.nb;
  restored.set_persisted(t1.end.parameter_state(), t1.end.state_filter_state());
  AxisEstimator other(f.s.axes[0].nominal, f.s.axes[0].plant.x0, f.s.filter, f.s.state_filter);
  other.restore(restored);
  FilterSnapshot again;
  other.save(again);
  EXPECT_EQ(again.parameter_state(), raw);
  EXPECT_EQ(again.qx, t1.end.qx);
  EXPECT_THROW(restored.set_persisted({1.0, 2.0}, {0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(restored.set_persisted(raw, {0.0}), std::invalid_argument);
}

TEST(FilterSnapshot, ResetIsTheFreshlyConstructedFilter) {
  Fixture f;
  FilterSnapshot fresh;
  f.est.save(fresh);
  run_trial(f.s, f.learner, f.est, f.plant, 0);
  f.learner.set_input(Eigen::VectorXd::Constant(f.s.samples, 2.0));
  run_trial(f.s, f.learner, f.est, f.plant, 1);
  FilterSnapshot moved;
  f.est.save(moved);
  ASSERT_NE(moved.parameter_state(), fresh.parameter_state());
  f.est.reset();
  FilterSnapshot after;
  f.est.save(after);
  EXPECT_EQ(after.parameter_state(), fresh.parameter_state());
  EXPECT_EQ(after.qx, fresh.qx);
}

TEST(TrialLearning, TheCorrectionsGuardJudgesTheSamplesTheCorrectionActsOn) {
  // A sensor that drifted 5 cm: in trial 2, y(1..5) start that far off the reference whatever the
  // input, and the correction (start_sample 5) acts from y(6) on. The next trial's in-trial error
  // limit is cut_error times the largest error there, not times the start's 5 cm.
  Fixture f;
  LearnerConfig lc;
  lc.within_trial.mode = WithinTrialMode::inverse;
  AxisLearner learner{f.s.axes[0].nominal, f.s.axes[0].plant.x0, f.s.reference.tracked(0), lc};
  // Trials 0 and 1 run uncorrected (trial 1 for the structure check), then trial 2.
  for (int i = 0; i < 2; ++i) {
    const Trial t0 = run_trial(f.s, learner, f.est, f.plant, i);
    learn_trial(learner, {t0.r, t0.y, t0.yf, nullptr, t0.u, t0.end, true}, {});
  }
  ASSERT_FALSE(learner.planner().needs_structure_check());
  Trial t = run_trial(f.s, learner, f.est, f.plant, 2);
  for (int k = 1; k <= 5; ++k) t.y(k) = t.r(k) + 5e-2;
  double later = 0.0;
  for (int k = 6; k <= f.s.samples; ++k) later = std::max(later, std::abs(t.r(k) - t.y(k)));
  ASSERT_LT(later, 1e-2);
  CorrectionReport corrected;
  corrected.active = 190;
  const TrialLearning step =
      learn_trial(learner, {t.r, t.y, t.yf, nullptr, t.u, t.end, true, &corrected}, {});
  ASSERT_TRUE(step.learned);
  EXPECT_DOUBLE_EQ(step.plan.error_limit, WithinTrialConfig{}.cut_error * later);
  EXPECT_DOUBLE_EQ(step.error.max_abs, 5e-2);  // the report is of the whole trial
}

// The within-trial correction (learning/within_trial.hpp, spec section 9): the one-step inverse
// on a known estimate, its clip and start, no allocation in the loop's path, the guard, the
// planning-time map check and the robustness filter, the structure check's place in the
// planner, and the scenario keys (akf-ilc-sim's results: test_within_trial_experiment.cpp).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "open_loop_trial.hpp"
#include <akfilc/learning/within_trial.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

namespace {

/// A filter that keeps its prior (every sample gated), stepped through u(0..k-1), y(1..k).
ParameterFilter known_filter(const ArxModel& m, const std::vector<double>& u,
                             const std::vector<double>& y) {
  ParameterFilterConfig fc;
  fc.u_gate = 1e9;  // no update: theta^ stays the model given
  ParameterFilter f(m, fc);
  f.begin_trial(m, y[0]);
  for (std::size_t k = 0; k + 1 < y.size(); ++k) f.step(u[k], y[k + 1]);
  return f;
}

CorrectionPlan open_plan(double gain) {
  CorrectionPlan p;
  p.gain = gain;
  p.clip = 100.0;
  p.start_sample = 0;
  return p;
}

ArxModel second_order_x() {  // config/scenarios/second-order.yaml, axis X
  return ArxModel::from_transfer_function(
      TransferFunction({1.6e-4, 1.164e-4}, {1.0, -1.5324, 0.55944}), 0.0, 2, 2);
}

ArxModel paper_x() {
  return ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0.0, 1,
                                          1);
}

/// A planner whose structure check has passed on an uncorrected trial of the paper's X axis.
CorrectionPlanner judged_planner(const WithinTrialConfig& wt) {
  CorrectionPlanner p(wt, Weights{}, 0.01);
  const auto t = test::open_loop_trial(paper_x(), 20.0, 5e-6, 1);
  p.judge_structure(t.y, t.u, nullptr, 1, 1);
  return p;
}

}  // namespace

TEST(WithinTrialCorrection, IsTheOneStepInverseOfTheEstimate) {
  ArxModel m =
      ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0.0, 1, 1);
  m.set_offset(1e-4);
  const ParameterFilter f = known_filter(m, {2.0, 3.0}, {0.01, 0.011, 0.013});
  WithinTrialCorrection c;
  c.begin_trial(open_plan(0.5), 4.0);
  const double u_ff = 3.5;
  const double r_next = 0.016;
  // y^(k+1 | u_ff) = a y(k) + b u_ff + gamma with y(k) = 0.013.
  const double predicted = m.a[0] * 0.013 + m.b[0] * u_ff + m.gamma;
  const double expected = u_ff + 0.5 * (r_next - predicted) / m.b[0];
  EXPECT_NEAR(c.input(2, u_ff, r_next, 0.0, true, f), expected, 1e-12);
  EXPECT_EQ(c.report().active, 1);
}

TEST(WithinTrialCorrection, UsesThePastInputsAndOutputsOfAnArx22Model) {
  const ArxModel m = second_order_x();
  const ParameterFilter f = known_filter(m, {1.0, 2.0, 3.0}, {0.0, 0.001, 0.002, 0.004});
  WithinTrialCorrection c;
  c.begin_trial(open_plan(1.0), 5.0);
  // g = 1: the input that makes y^(k+1) = r(k+1) exactly, with u(k-1) = 3 and y(k-1) = 0.002.
  const double u = c.input(3, 2.5, 0.007, 0.0, true, f);
  const double y_next = m.a[0] * 0.004 + m.a[1] * 0.002 + m.b[0] * u + m.b[1] * 3.0 + m.gamma;
  EXPECT_NEAR(y_next, 0.007, 1e-12);
}

TEST(WithinTrialCorrection, ClipsAndStaysOffWhereThePlanSaysSo) {
  const ArxModel m =
      ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0.0, 1, 1);
  const ParameterFilter f = known_filter(m, {1.0}, {0.0, 0.001});
  WithinTrialCorrection c;
  CorrectionPlan p = open_plan(0.6);
  p.clip = 0.2;
  p.start_sample = 5;
  c.begin_trial(p, 10.0);
  EXPECT_DOUBLE_EQ(c.input(4, 1.0, 1.0, 0.0, true, f), 1.0);   // before start_sample
  EXPECT_DOUBLE_EQ(c.input(5, 1.0, 1.0, 0.0, true, f), 3.0);   // 1 + 0.2 * 10, clipped
  EXPECT_DOUBLE_EQ(c.input(6, 1.0, 1.0, 0.0, false, f), 1.0);  // y(k) lost
  EXPECT_EQ(c.report().clipped, 1);
  c.begin_trial(CorrectionPlan{}, 10.0);  // gain 0: trial 0, or the guard turned it off
  EXPECT_DOUBLE_EQ(c.input(50, 1.0, 1.0, 0.0, true, f), 1.0);
}

TEST(WithinTrialCorrection, TheGuardCutsItForTheRestOfTheTrial) {
  const ArxModel m =
      ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0.0, 1, 1);
  const ParameterFilter f = known_filter(m, {1.0}, {0.0, 0.001});
  WithinTrialCorrection c;
  CorrectionPlan p = open_plan(0.6);
  p.error_limit = 1e-3;
  c.begin_trial(p, 10.0);
  EXPECT_NE(c.input(1, 1.0, 0.002, 5e-4, true, f), 1.0);
  EXPECT_DOUBLE_EQ(c.input(2, 1.0, 0.002, 2e-3, true, f), 1.0);  // |e| above the limit
  EXPECT_DOUBLE_EQ(c.input(3, 1.0, 0.002, 0.0, true, f), 1.0);   // and stays off
  EXPECT_TRUE(c.report().cut);
  EXPECT_EQ(c.report().cut_sample, 2);
}

TEST(WithinTrialCorrection, TheErrorLimitWatchesOnlyTheSamplesItActsOn) {
  // y(start) is the homed start against the sensor's drift, before any correction: no cut there.
  const ParameterFilter f = known_filter(paper_x(), {1.0}, {0.0, 0.001});
  WithinTrialCorrection c;
  CorrectionPlan p = open_plan(0.6);
  p.start_sample = 5;
  p.error_limit = 1e-3;
  c.begin_trial(p, 10.0);
  EXPECT_NE(c.input(5, 1.0, 0.002, 5e-3, true, f), 1.0);
  EXPECT_FALSE(c.report().cut);
  EXPECT_DOUBLE_EQ(c.input(6, 1.0, 0.002, 5e-3, true, f), 1.0);
  EXPECT_EQ(c.report().cut_sample, 6);
}

TEST(WithinTrialCorrection, InputAllocatesNothing) {
  AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER();
  const ArxModel m = second_order_x();
  ParameterFilter f(m, {});
  f.begin_trial(m, 0.0);
  WithinTrialCorrection c;
  double sum = 0.0;
  std::size_t count = 0;
  {
    akfilc::test::AllocationCounter counter;
    c.begin_trial(open_plan(0.6), 2.0);
    for (int k = 0; k < 500; ++k) {
      const double u = c.input(k, std::sin(0.05 * k), 1e-3 * k, 0.0, true, f);
      f.step(u, 1e-3 * k + 1e-5 * std::cos(0.3 * k));
      sum += u;
    }
    count = counter.count();
  }
  EXPECT_EQ(count, 0U);
  EXPECT_GT(c.report().active, 400);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(CorrectionPlanner, TheMapCheckPassesFirstOrderAxesAndFiltersSecondOrderOnes) {
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  wt.filter_cutoff = 5.0;  // the robustness filter is off unless configured
  const CorrectionPlanner planner(wt, Weights{}, 0.01);
  const ArxModel x1 =
      ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0.0, 1, 1);
  // Spec section 9: |F| <= 0.82 at g = 0.3 on the paper's X, times the law's factor ~0.88.
  EXPECT_LT(planner.map_peak(x1, 0.3, false), 0.82);
  EXPECT_GT(planner.map_peak(x1, 0.3, false), 0.6);
  // ... and above 1 on second-order X at g = 0.3 (|F| 1.10 at 19 Hz, where the law barely
  // learns), below with the 5 Hz filter; at g = 0.6 |F| peaks at 0.91 (34 Hz).
  EXPECT_GT(planner.map_peak(second_order_x(), 0.3, false), 1.05);
  EXPECT_LT(planner.map_peak(second_order_x(), 0.3, true), 0.5);
  EXPECT_LT(planner.map_peak(second_order_x(), 0.6, false), 0.95);
}

TEST(CorrectionPlanner, PlansTheFilterWhereTheMapNeedsItAndBacksOffWhenTheErrorGrows) {
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  wt.filter_cutoff = 5.0;
  wt.gain = 0.3;  // the map exceeds 1 on second-order X
  CorrectionPlanner planner = judged_planner(wt);
  EXPECT_DOUBLE_EQ(planner.plan().gain, 0.0);  // trial 0: off
  Eigen::VectorXd u = Eigen::VectorXd::Zero(200);
  u(100) = 1.0;  // an impulse: the filter spreads it
  ErrorStats e{1e-3, 1e-3, 2e-3, 1e-2};
  const CorrectionPlan& p = planner.plan_next(e, {}, second_order_x(), u);
  EXPECT_DOUBLE_EQ(p.gain, 0.3);
  EXPECT_EQ(planner.counters().filtered, 1);
  EXPECT_LT(u(100), 0.5);
  EXPECT_NEAR(u.sum(), 1.0, 1e-3);  // unit DC gain
  // The corrected trial's error grew 3x: the gain is halved.
  ErrorStats worse{3e-3, 3e-3, 6e-3, 3e-2};
  EXPECT_DOUBLE_EQ(planner.plan_next(worse, {}, second_order_x(), u).gain, 0.15);
  EXPECT_EQ(planner.counters().backoffs, 1);
  // A trial that did not grow lets it recover, by 1.25.
  EXPECT_DOUBLE_EQ(planner.plan_next(e, {}, second_order_x(), u).gain, 0.1875);
  // A trial the in-trial guard cut turns it off for good.
  CorrectionReport cut;
  cut.cut = true;
  cut.active = 20;
  planner.plan_next(e, cut, second_order_x(), u);
  EXPECT_TRUE(planner.counters().disabled);
  EXPECT_EQ(planner.counters().cuts, 1);
  EXPECT_DOUBLE_EQ(planner.plan().gain, 0.0);
  EXPECT_DOUBLE_EQ(planner.plan_next(e, {}, second_order_x(), u).gain, 0.0);
}

TEST(CorrectionPlanner, GrowthTheCorrectionReducedIsThePlantsAndKeepsTheGain) {
  // A plant that jumped between trials: the error grew 3x, but on the trial's model it would
  // have been 4x without the correction. The gain stays; growth it did not reduce halves it.
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  CorrectionPlanner planner = judged_planner(wt);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(200);
  const ErrorStats e{1e-3, 1e-3, 2e-3, 1e-2};
  const ErrorStats worse{3e-3, 3e-3, 6e-3, 3e-2};
  planner.plan_next(e, {}, paper_x(), u);
  planner.plan_next(e, {}, paper_x(), u);
  CorrectionReport helped;
  helped.active = 190;
  helped.uncorrected_norm = 4e-2;
  EXPECT_DOUBLE_EQ(planner.plan_next(worse, helped, paper_x(), u).gain, 0.6);
  EXPECT_EQ(planner.counters().backoffs, 0);
  CorrectionReport hurt = helped;
  hurt.uncorrected_norm = 2e-2;
  planner.plan_next(e, {}, paper_x(), u);
  EXPECT_DOUBLE_EQ(planner.plan_next(worse, hurt, paper_x(), u).gain, 0.3);
  EXPECT_EQ(planner.counters().backoffs, 1);
}

TEST(CorrectionPlanner, TheErrorLimitIsOfTheRecentCorrectedTrialsNotOfTheLastLuckyOne) {
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  CorrectionPlanner planner = judged_planner(wt);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(200);
  CorrectionReport corrected;
  corrected.active = 190;
  planner.plan_next({0.05, 0.07, 0.2, 1.0}, {}, paper_x(), u);  // trial 0, uncorrected
  EXPECT_EQ(planner.plan().error_limit, std::numeric_limits<double>::infinity());
  planner.plan_next({1e-4, 2e-4, 1e-3, 3e-3}, corrected, paper_x(), u);
  planner.plan_next({1e-6, 2e-6, 1e-5, 3e-5}, corrected, paper_x(), u);
  EXPECT_DOUBLE_EQ(planner.plan().error_limit, wt.cut_error * 1e-3);
}

TEST(CorrectionPlanner, ACreepTheCorrectionReducedKeepsTheGain) {
  // Six corrected trials, each 1.2x the one before (3x in all). Where the error would have been
  // 100x larger without the correction (a walking plant the correction follows), the gain stays;
  // where nothing says so (an unmodelled delay), the creep halves it.
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  CorrectionPlanner followed = judged_planner(wt);
  CorrectionPlanner unknown = judged_planner(wt);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(200);
  CorrectionReport helped;
  helped.active = 190;
  CorrectionReport silent = helped;
  for (int i = 0; i < 7; ++i) {
    const double n = 1e-3 * std::pow(1.2, i);
    helped.uncorrected_norm = 100.0 * n;
    followed.plan_next({n / 14, n / 14, n / 5, n}, i == 0 ? CorrectionReport{} : helped, paper_x(),
                       u);
    unknown.plan_next({n / 14, n / 14, n / 5, n}, i == 0 ? CorrectionReport{} : silent, paper_x(),
                      u);
  }
  EXPECT_EQ(followed.counters().backoffs, 0);
  EXPECT_DOUBLE_EQ(followed.plan().gain, 0.6);
  EXPECT_EQ(unknown.counters().backoffs, 1);
  EXPECT_DOUBLE_EQ(unknown.plan().gain, 0.3);
}

TEST(CorrectionPlanner, WithoutTheFilterAMapAboveTheLimitAtEveryGainTurnsTheCorrectionOff) {
  // The default: on second-order X at g = 0.3 the map exceeds 1 and halving the gain does not
  // bring it below the limit before min_gain, so the trial runs uncorrected and u is untouched.
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  wt.gain = 0.3;
  CorrectionPlanner planner = judged_planner(wt);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(200);
  u(100) = 1.0;
  const CorrectionPlan& p = planner.plan_next({1e-3, 1e-3, 2e-3, 1e-2}, {}, second_order_x(), u);
  EXPECT_DOUBLE_EQ(p.gain, 0.0);
  EXPECT_EQ(planner.counters().filtered, 0);
  EXPECT_DOUBLE_EQ(u(100), 1.0);
  EXPECT_FALSE(planner.counters().disabled);  // planned again on the next trial's model
}

TEST(CorrectionPlanner, StateRoundTrips) {
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  CorrectionPlanner a = judged_planner(wt);
  Eigen::VectorXd u = Eigen::VectorXd::Ones(20);
  a.plan_next({1e-3, 1e-3, 2e-3, 1e-2}, {}, second_order_x(), u);
  a.plan_next({3e-3, 3e-3, 6e-3, 3e-2}, {}, second_order_x(), u);
  CorrectionPlanner b(wt, Weights{}, 0.01);
  b.import_state(a.export_state());
  EXPECT_DOUBLE_EQ(b.plan().gain, a.plan().gain);
  EXPECT_DOUBLE_EQ(b.guard_gain(), a.guard_gain());
  EXPECT_EQ(b.counters().backoffs, 1);
  EXPECT_THROW(b.import_state({1.0, 2.0}), std::invalid_argument);
  // The recent maxima set the next error limit, and a state written before them still loads.
  CorrectionReport corrected;
  corrected.active = 190;
  a.plan_next({1e-3, 1e-3, 2e-3, 1e-2}, corrected, second_order_x(), u);
  b.import_state(a.export_state());
  EXPECT_DOUBLE_EQ(b.plan_next({1e-3, 1e-3, 1e-3, 1e-2}, corrected, paper_x(), u).error_limit,
                   wt.cut_error * 2e-3);
  std::vector<double> older = a.export_state();
  older.erase(std::find(older.begin() + 15, older.end(), -1.0), older.end());
  EXPECT_NO_THROW(b.import_state(older));
  EXPECT_TRUE(b.needs_structure_check());  // a state from before the check: judged again
  // The state written just before the check (the recent maxima, no verdict): the same; the
  // next trial runs uncorrected to be judged, and after data that fit the correction is back.
  std::vector<double> before_check = a.export_state();
  before_check.resize(before_check.size() - 4);
  EXPECT_NO_THROW(b.import_state(before_check));
  EXPECT_TRUE(b.needs_structure_check());
  EXPECT_DOUBLE_EQ(b.plan_next({1e-3, 1e-3, 1e-3, 1e-2}, corrected, paper_x(), u).gain, 0.0);
  const auto fits = test::open_loop_trial(paper_x(), 20.0, 5e-6, 3);
  b.judge_structure(fits.y, fits.u, nullptr, 1, 1);
  EXPECT_GT(b.plan_next({1e-3, 1e-3, 1e-3, 1e-2}, {}, paper_x(), u).gain, 0.0);
  b.import_state(a.export_state());
  EXPECT_FALSE(b.needs_structure_check());
  EXPECT_DOUBLE_EQ(b.counters().structure_excess, a.counters().structure_excess);
  EXPECT_EQ(b.counters().structure_lag, a.counters().structure_lag);
}

TEST(CorrectionPlanner, RunsNothingUntilAnUncorrectedTrialFitsTheModelAndNeverAfterOneThatDoesNot) {
  WithinTrialConfig wt;
  wt.mode = WithinTrialMode::inverse;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(200);
  const ErrorStats e{1e-3, 1e-3, 2e-3, 1e-2};
  CorrectionPlanner fits(wt, Weights{}, 0.01);
  CorrectionPlanner delayed(wt, Weights{}, 0.01);
  EXPECT_DOUBLE_EQ(fits.plan_next(e, {}, paper_x(), u).gain, 0.0);  // not judged yet
  // Trial 0 (u = 0) cannot be judged; trial 1 can.
  const auto t0 = test::open_loop_trial(paper_x(), 0.0, 5e-6, 1);
  fits.judge_structure(t0.y, t0.u, nullptr, 1, 1);
  EXPECT_TRUE(fits.needs_structure_check());
  const auto t1 = test::open_loop_trial(paper_x(), 20.0, 5e-6, 2);
  fits.judge_structure(t1.y, t1.u, nullptr, 1, 1);
  EXPECT_FALSE(fits.needs_structure_check());
  EXPECT_LT(fits.counters().structure_excess, wt.structure_limit);
  EXPECT_DOUBLE_EQ(fits.plan_next(e, {}, paper_x(), u).gain, 0.6);
  // The same axis with a one-sample delay in its drive: off for good, and why is counted.
  const auto late = test::open_loop_trial(paper_x(), 20.0, 5e-6, 2, {1, 0.0});
  delayed.judge_structure(late.y, late.u, nullptr, 1, 1);
  EXPECT_TRUE(delayed.counters().disabled);
  EXPECT_GT(delayed.counters().structure_excess, wt.structure_limit);
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(delayed.plan_next(e, {}, paper_x(), u).gain, 0.0);
  // A limit the operator raised accepts it.
  wt.structure_limit = 2.0;
  CorrectionPlanner accepting(wt, Weights{}, 0.01);
  accepting.judge_structure(late.y, late.u, nullptr, 1, 1);
  EXPECT_DOUBLE_EQ(accepting.plan_next(e, {}, paper_x(), u).gain, 0.6);
}

TEST(ZeroPhaseLowpass, KeepsAConstantAndHasNoLag) {
  Eigen::VectorXd c = Eigen::VectorXd::Constant(50, 2.0);
  zero_phase_lowpass(c, 0.7);
  EXPECT_NEAR((c.array() - 2.0).abs().maxCoeff(), 0.0, 1e-12);
  Eigen::VectorXd bump = Eigen::VectorXd::Zero(101);
  bump(50) = 1.0;
  zero_phase_lowpass(bump, 0.7);
  Eigen::Index peak = 0;
  bump.maxCoeff(&peak);
  EXPECT_EQ(peak, 50);  // zero phase: the peak does not move
  EXPECT_NEAR(bump(45), bump(55), 1e-12);
}

TEST(WithinTrialScenario, ReadsTheLearningBlockAndAnAxisOverride) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/wt_scenario.yaml";
  {
    std::ofstream f(path);
    f << "learning: {within_trial: {mode: inverse, gain: 0.4, start_sample: 7}}\n"
         "axes:\n  - {name: X, within_trial: {gain: 0.2}, plant: {actuator_lag: 0.3, delay: 2}}\n"
         "  - {name: Y}\n";
  }
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.axes[0].within_trial.mode, WithinTrialMode::inverse);  // from the learning block
  EXPECT_DOUBLE_EQ(s.axes[0].within_trial.gain, 0.2);
  EXPECT_EQ(s.axes[0].within_trial.start_sample, 7);
  EXPECT_DOUBLE_EQ(s.axes[1].within_trial.gain, 0.4);
  EXPECT_DOUBLE_EQ(s.axes[0].plant.actuator_lag, 0.3);
  EXPECT_EQ(s.axes[0].plant.delay, 2);
  {
    std::ofstream f(path);
    f << "learning: {within_trial: {clip: -1}}\naxes:\n  - {name: X}\n  - {name: Y}\n";
  }
  EXPECT_THROW(load_scenario(path), ConfigError);
}

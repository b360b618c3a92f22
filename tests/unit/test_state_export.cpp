// The learned state leaves and re-enters the core exactly: a learner and a filter restored from
// their exported state continue bit for bit like the originals (what a daemon restart relies on).
#include <gtest/gtest.h>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc;

TEST(StateExport, LearnerAndFilterRestoredContinueBitForBit) {
  const Scenario s = builtin_scenario("paper");
  const AxisScenario& ax = s.axes[0];
  LearnerConfig lc;
  AxisLearner a(ax.nominal, ax.plant.x0, s.reference.tracked(0), lc);
  AxisEstimator est(ax.nominal, ax.plant.x0, s.filter, s.state_filter);
  AxisPlant plant(ax.plant, 1, 0);
  const Eigen::VectorXd r = s.reference.tracked(0);
  // With the trial's signals, so that auto scores its candidates (by the tracking their plans
  // gave: the plans are part of the state).
  auto trial = [&](AxisLearner& learner, AxisEstimator& e, AxisPlant& p, int i) {
    Eigen::VectorXd y(s.samples + 1);
    y(0) = p.begin_trial(i).measured;
    e.begin_trial(learner.prior(), y(0));
    const Eigen::VectorXd u = learner.input();
    for (int k = 0; k < s.samples; ++k) {
      y(k + 1) = p.step(u(k)).measured;
      e.step(u(k), y(k + 1));
    }
    const TrialSignals signals{u, y, ax.plant.x0, nullptr};
    return learner.learn(r - y.tail(s.samples), e.estimate(), &signals);
  };
  for (int i = 0; i < 8; ++i) trial(a, est, plant, i);

  AxisLearner b(ax.nominal, ax.plant.x0, r, lc);
  b.import_state(a.export_state());
  AxisEstimator est_b(ax.nominal, ax.plant.x0, s.filter, s.state_filter);
  std::vector<double> raw(static_cast<std::size_t>(est.parameter_filter().state_size()));
  est.parameter_filter().write_state(raw.data());
  est_b.parameter_filter().read_state(raw.data());
  AxisPlant plant_b(ax.plant, 1, 0);
  for (int i = 8; i < 14; ++i) {
    const LearnOutcome oa = trial(a, est, plant, i);
    const LearnOutcome ob = trial(b, est_b, plant_b, i);
    EXPECT_EQ(oa.error.mae, ob.error.mae) << "trial " << i;
    EXPECT_EQ(a.input(), b.input()) << "trial " << i;
    EXPECT_EQ(oa.predictor, ob.predictor);
    EXPECT_EQ(oa.scores, ob.scores) << "trial " << i;
  }
  EXPECT_GT(a.predictor().scored(), 8);
}

TEST(StateExport, ImportRejectsStateOfOtherShape) {
  const Scenario s = builtin_scenario("paper");
  AxisLearner a(s.axes[0].nominal, 0.0, s.reference.tracked(0), {});
  auto state = a.export_state();
  state[0].second.pop_back();  // an input of N - 1 samples
  EXPECT_THROW(a.import_state(state), std::invalid_argument);
  Predictor p(PredictorKind::automatic, s.axes[0].nominal);
  EXPECT_THROW(p.import_state({1.0, 2.0}), std::invalid_argument);
  // A state written before the candidates' plans were kept still loads.
  auto older = a.export_state();
  std::erase_if(older, [](const auto& kv) { return kv.first == "candidate_plans"; });
  ASSERT_EQ(older.size() + 1, a.export_state().size());
  EXPECT_NO_THROW(a.import_state(older));
  auto bad = a.export_state();
  for (auto& [k, v] : bad)
    if (k == "candidate_plans") v.assign(7, 0.0);
  EXPECT_THROW(a.import_state(bad), std::invalid_argument);
}

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include <akfilc/estimation/predictor.hpp>

using namespace akfilc;

namespace {

ArxModel model(double a, double b, double o) {
  ArxModel m;
  m.a[0] = a;
  m.b[0] = b;
  m.set_offset(o);
  return m;
}

TrialEstimate estimate(const ArxModel& m, double std_a, double std_b, double std_g) {
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(3, 3);
  P.diagonal() << std_a * std_a, std_b * std_b, std_g * std_g;
  return {m, P};
}

}  // namespace

TEST(Predictor, HoldRepeatsTheLatestEstimate) {
  const ArxModel nom = model(0.9324, 0.000691, 0);
  Predictor p(PredictorKind::hold, nom);
  EXPECT_EQ(p.predict().b[0], nom.b[0]);
  p.observe(estimate(model(0.93, 0.0007, 1e-4), 1e-4, 1e-7, 1e-8));
  EXPECT_DOUBLE_EQ(p.predict().b[0], 0.0007);
  EXPECT_NEAR(p.predict().offset(), 1e-4, 1e-15);
}

TEST(Predictor, TrendPredictsLinearWearAndDriftAfterAFewTrials) {
  const double a0 = 0.9324, b0 = 0.000691;
  std::mt19937 rng(1);
  const double noise_b = 1e-4 * b0;  // estimation noise, relative 1e-4
  const double noise_o = 0.5e-6;
  std::normal_distribution<double> nb(0.0, noise_b), no(0.0, noise_o), na(0.0, 1e-5);
  Predictor p(PredictorKind::trend, model(a0, b0, 0));
  for (int i = 0; i < 12; ++i) {
    const double b = b0 * (1 - 0.01 * i) + nb(rng);
    const double o = 50e-6 * i + no(rng);
    const ArxModel est = model(a0 + na(rng), b, o);
    p.observe(estimate(est, 1e-5, noise_b, noise_o * (1 - a0)));
    if (i >= 5) {
      const ArxModel next = p.predict();
      EXPECT_NEAR(next.b[0], b0 * (1 - 0.01 * (i + 1)), 4 * noise_b) << "trial " << i;
      EXPECT_NEAR(next.offset(), 50e-6 * (i + 1), 4 * noise_o) << "trial " << i;
    }
  }
  EXPECT_NEAR(p.rates()[1], -0.01 * b0, 0.05 * 0.01 * b0);
}

TEST(Predictor, AutoHoldsAConstantPlantAndFollowsADriftingOne) {
  const double a0 = 0.9608, b0 = 0.00098;
  for (bool drifting : {false, true}) {
    std::mt19937 rng(drifting ? 3 : 4);
    std::normal_distribution<double> nb(0.0, 3e-4 * b0), no(0.0, 2e-6), na(0.0, 2e-4);
    Predictor p(PredictorKind::automatic, model(a0, b0, 0));
    int trend_trials = 0;
    for (int i = 0; i < 50; ++i) {
      const double k = drifting ? i : 0.0;
      p.observe(estimate(model(a0 + na(rng), b0 * (1 - 0.01 * k) + nb(rng), 50e-6 * k + no(rng)),
                         2e-4, 3e-4 * b0, 2e-6 * (1 - a0)));
      if (p.uses_trend()[1] || p.uses_trend()[2]) ++trend_trials;
    }
    if (drifting) {
      EXPECT_TRUE(p.uses_trend()[1]) << p.describe();
      EXPECT_TRUE(p.uses_trend()[2]) << p.describe();
      EXPECT_GT(trend_trials, 40);
    } else {
      EXPECT_EQ(trend_trials, 0) << p.describe();
      EXPECT_EQ(p.describe(), "auto(hold)");
    }
  }
}

TEST(Predictor, NeverPlansWithAnUnstableModel) {
  // a rises 0.96, 0.98, 0.995: the trend would predict about 1.01.
  Predictor p(PredictorKind::trend, model(0.9, 0.001, 0));
  for (double a : {0.96, 0.98, 0.995}) p.observe(estimate(model(a, 0.001, 0), 1e-6, 1e-8, 1e-9));
  EXPECT_TRUE(p.predict().is_stable());
  EXPECT_DOUBLE_EQ(p.predict().a[0], 0.995);  // falls back to the latest estimate
  EXPECT_GE(p.guarded(), 1);
}

TEST(Predictor, ParsesNames) {
  EXPECT_EQ(parse_predictor("auto"), PredictorKind::automatic);
  EXPECT_EQ(parse_predictor("trend"), PredictorKind::trend);
  EXPECT_THROW(parse_predictor("magic"), std::invalid_argument);
}

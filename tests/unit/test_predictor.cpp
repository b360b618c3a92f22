#include <cmath>
#include <cstdint>
#include <random>

#include <gtest/gtest.h>

#include <akfilc/estimation/model_guard.hpp>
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

// auto scores each candidate by the next trial's recorded output: here the "estimates" are the
// true plant of each trial plus estimation noise, and the output is that plant's response to a
// fixed input plus measurement noise.
TEST(Predictor, AutoHoldsAConstantPlantAndFollowsADriftingOne) {
  const double a0 = 0.9608, b0 = 0.00098;
  const int N = 200;
  Eigen::VectorXd u(N);
  for (int k = 0; k < N; ++k) u(k) = 2.0 + std::sin(0.05 * k);
  for (bool drifting : {false, true}) {
    std::mt19937 rng(drifting ? 3 : 4);
    std::normal_distribution<double> nb(0.0, 3e-4 * b0), no(0.0, 2e-6), na(0.0, 2e-5),
        nv(0.0, 5e-6);
    Predictor p(PredictorKind::automatic, model(a0, b0, 0));
    int trend_trials = 0;
    for (int i = 0; i < 40; ++i) {
      const double k = drifting ? i : 0.0;
      const ArxModel plant = model(a0, b0 * (1 - 0.01 * k), 50e-6 * k);
      Eigen::VectorXd y(N + 1);
      y(0) = plant.offset();
      y.tail(N) = simulate(plant, 0.0, u);
      for (int j = 0; j <= N; ++j) y(j) += nv(rng);
      const ArxModel est =
          model(plant.a[0] + na(rng), plant.b[0] + nb(rng), plant.offset() + no(rng));
      const TrialSignals signals{u, y, 0.0, nullptr};
      p.observe(estimate(est, 2e-5, 3e-4 * b0, 2e-6 * (1 - a0)), &signals);
      if (p.choice() != 0) ++trend_trials;
    }
    EXPECT_GT(p.scored(), 30);
    if (drifting) {
      EXPECT_GE(p.choice(), 2) << p.describe();  // follows at least gain and offset
      EXPECT_GT(trend_trials, 30);
      const auto j = p.scores();
      EXPECT_LT(j[static_cast<std::size_t>(p.choice())], 0.5 * j[0]);
    } else {
      EXPECT_EQ(trend_trials, 0) << p.describe();
      EXPECT_EQ(p.describe(), "auto(hold)");
    }
  }
}

TEST(Predictor, ExportImportContinuesExactly) {
  const ArxModel nom = model(0.9324, 0.000691, 0);
  Predictor a(PredictorKind::automatic, nom);
  const int N = 20;
  Eigen::VectorXd u = Eigen::VectorXd::Constant(N, 1.0);
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(N + 1, 0.0, 1e-3);
  std::vector<std::uint8_t> valid(N + 1, 1);
  valid[5] = 0;
  for (int i = 0; i < 6; ++i) {
    const TrialSignals s{u, y, 0.0, valid.data()};
    a.observe(estimate(model(0.93, 0.0007 * (1 - 0.01 * i), 1e-5 * i), 1e-4, 1e-7, 1e-8), &s);
  }
  Predictor b(PredictorKind::automatic, nom);
  b.import_state(a.export_state());
  const TrialSignals s{u, y, 0.0, valid.data()};
  a.observe(estimate(model(0.93, 0.00066, 7e-5), 1e-4, 1e-7, 1e-8), &s);
  b.observe(estimate(model(0.93, 0.00066, 7e-5), 1e-4, 1e-7, 1e-8), &s);
  EXPECT_EQ(a.scores(), b.scores());
  EXPECT_EQ(a.predict().b, b.predict().b);
  EXPECT_EQ(a.export_state(), b.export_state());
  auto bad = a.export_state();
  bad.pop_back();
  EXPECT_THROW(b.import_state(bad), std::invalid_argument);
}

TEST(Predictor, AStateWrittenBeforeTheResponseTrendStillLoads) {
  // The response trend's part is the state's tail: without it, it starts from hold's score.
  const ArxModel nom = model(0.9324, 0.000691, 0);
  Predictor a(PredictorKind::automatic, nom);
  const int N = 20;
  Eigen::VectorXd u = Eigen::VectorXd::Constant(N, 1.0);
  Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(N + 1, 0.0, 1e-3);
  for (int i = 0; i < 6; ++i) {
    const TrialSignals s{u, y, 0.0, nullptr};
    a.observe(estimate(model(0.93, 0.0007 * (1 - 0.01 * i), 1e-5 * i), 1e-4, 1e-7, 1e-8), &s);
  }
  auto old = a.export_state();
  const std::size_t tail = 2 * 3 + 1;  // score and model of the response trend, previous model
  old.resize(old.size() - tail);
  Predictor b(PredictorKind::automatic, nom);
  b.import_state(old);
  EXPECT_EQ(b.scores()[4], b.scores()[0]);
  EXPECT_EQ(b.current().b, a.current().b);
  EXPECT_EQ(b.forecast().model.b, a.forecast().model.b);
  old.pop_back();
  EXPECT_THROW(b.import_state(old), std::invalid_argument);
}

TEST(ModelGuard, RefusesUnstableCancellingAndGainlessModels) {
  ArxModel nom;
  nom.na = nom.nb = 2;
  nom.a = {1.5324, -0.55944};  // poles 0.9324 and 0.6
  nom.b = {1.6e-4, 1.164e-4};  // zero -0.7275
  EXPECT_EQ(model_problem(nom, nom), "");
  ArxModel cancel = nom;
  cancel.b = {1.6e-4, -0.605 * 1.6e-4};  // zero 0.605, next to the pole 0.6
  EXPECT_NE(model_problem(cancel, nom).find("nearly cancel"), std::string::npos);
  ArxModel unstable = nom;
  unstable.a = {1.5324, -0.5};  // a pole above 1
  EXPECT_NE(model_problem(unstable, nom).find("outside"), std::string::npos);
  ArxModel flipped = nom;  // the filter correcting a nominal model of the wrong sign
  flipped.b = {-1.6e-4, -1.164e-4};
  EXPECT_EQ(model_problem(flipped, nom), "");
  ArxModel no_gain = nom;
  no_gain.b = {1.6e-4, -1.6e-4};  // B(1) = 0
  EXPECT_NE(model_problem(no_gain, nom).find("zero"), std::string::npos);
}

TEST(Predictor, ACancellingPredictionFallsBackAndIsCounted) {
  ArxModel nom;
  nom.na = nom.nb = 2;
  nom.a = {1.5324, -0.55944};
  nom.b = {1.6e-4, 1.164e-4};
  ArxModel cancel = nom;
  cancel.b = {1.6e-4, -0.605 * 1.6e-4};
  Predictor p(PredictorKind::hold, nom);
  Eigen::MatrixXd P = Eigen::MatrixXd::Identity(5, 5) * 1e-12;
  p.observe({cancel, P});
  EXPECT_EQ(p.guarded(), 1);
  EXPECT_NE(p.guard_reason().find("nearly cancel"), std::string::npos);
  EXPECT_EQ(p.predict().b, nom.b);  // the latest estimate fails too: the nominal model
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

// learning.bandwidth_hz (docs/algorithm.md 6, "The weights"): the law removes half the error at the
// learning bandwidth per trial, whatever the axis's gain or order; a fixed rho does not.

#include <cmath>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/learning_bandwidth.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc {
namespace {

constexpr double kPeriod = 0.01;
constexpr int kSamples = 600;

ArxModel first_order(double a, double b) {
  ArxModel m;
  m.a[0] = a;
  m.b[0] = b;
  return m;
}

ArxModel paper_x() {
  return first_order(0.9324, 0.000691);
}

ArxModel second_order_x() {  // poles 0.9324 and 0.6, the paper's X DC gain
  ArxModel m;
  m.na = 2;
  m.nb = 2;
  m.a = {1.5324, -0.55944, 0.0};
  m.b = {1.6e-4, 1.164e-4, 0.0};
  return m;
}

/// ||e_{i+1}|| / ||e_i|| over the middle of the trial (away from the horizon's ends) after one
/// update of the law with the exact model, for an error that is a sine at f [Hz].
double error_ratio_after_one_trial(const ArxModel& m, const Weights& w, double f) {
  Eigen::VectorXd e(kSamples);
  for (int k = 0; k < kSamples; ++k) e(k) = std::sin(2.0 * std::numbers::pi * f * k * kPeriod);
  Eigen::VectorXd du;
  RiccatiSolver().solve(m, w, e, du);
  const Eigen::VectorXd next = e - apply_lifted(m, du);
  const auto mid = Eigen::seqN(kSamples / 4, kSamples / 2);
  return next(mid).norm() / e(mid).norm();
}

TEST(LearningBandwidth, RhoIsQTimesTheModelsSquaredGainThere) {
  const ArxModel m = paper_x();
  const double w = 2.0 * std::numbers::pi * 10.0 * kPeriod;
  const double gain2 = m.b[0] * m.b[0] / (1.0 - 2.0 * m.a[0] * std::cos(w) + m.a[0] * m.a[0]);
  EXPECT_NEAR(bandwidth_rho(m, 1000.0, 10.0, kPeriod), 1000.0 * gain2, 1e-12 * 1000.0 * gain2);
  // The paper's rho = 1e-3 with q = 1000 is a learning bandwidth of about 11.6 Hz on its X axis.
  EXPECT_NEAR(bandwidth_rho(m, 1000.0, 11.6, kPeriod), 1e-3, 0.02e-3);
  EXPECT_NEAR(equivalent_bandwidth(m, 1000.0, 1e-3, kPeriod), 11.6, 0.1);
  EXPECT_DOUBLE_EQ(equivalent_bandwidth(m, 1000.0, 1e-12, kPeriod), 50.0);  // learns everywhere
}

TEST(LearningBandwidth, HalvesTheErrorThereWhateverTheAxissGainOrOrder) {
  ArxModel tenfold = paper_x();
  tenfold.b[0] *= 10.0;
  const std::vector<ArxModel> axes = {paper_x(), tenfold, second_order_x()};
  constexpr double kBandwidth = 8.0;
  std::vector<double> fixed;
  for (const ArxModel& m : axes) {
    Weights w;
    w.rho = bandwidth_rho(m, w.q, kBandwidth, kPeriod);
    EXPECT_NEAR(error_ratio_after_one_trial(m, w, kBandwidth), 0.5, 0.05);
    // Below it the law removes more, above it less.
    EXPECT_LT(error_ratio_after_one_trial(m, w, kBandwidth / 4), 0.2);
    EXPECT_GT(error_ratio_after_one_trial(m, w, kBandwidth * 3), 0.75);
    fixed.push_back(error_ratio_after_one_trial(m, Weights{}, kBandwidth));
  }
  // rho = 1e-3 for all three: a third of the error left on X, almost none on the tenfold gain,
  // half on the second-order axis.
  EXPECT_NEAR(fixed[0], 0.33, 0.05);
  EXPECT_LT(fixed[1], 0.02);
  EXPECT_NEAR(fixed[2], 0.5, 0.05);
}

TEST(LearningBandwidth, TheLearnerResolvesRhoOnItsNominalModel) {
  LearnerConfig c;
  c.weights.bandwidth_hz = 8.0;
  c.period = kPeriod;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(200, 0.01);
  AxisLearner learner(second_order_x(), 0.0, r, c);
  const LearnOutcome out = learner.learn_with_models(r, second_order_x(), second_order_x());
  EXPECT_NEAR(out.rho, bandwidth_rho(second_order_x(), 1000.0, 8.0, kPeriod), 1e-15);
  EXPECT_NEAR(out.rho, 0.99e-3, 0.02e-3);
}

std::string scenario_with(const std::string& learning,
                          const std::string& axes = "  - {name: X}\n  - {name: Y}\n") {
  const std::string path = ::testing::TempDir() + "/bandwidth_scenario.yaml";
  std::ofstream(path) << "learning: " << learning << "\naxes:\n" << axes;
  return path;
}

TEST(LearningBandwidth, AScenarioGivesRhoOrABandwidthBelowNyquist) {
  EXPECT_DOUBLE_EQ(load_scenario(scenario_with("{bandwidth_hz: 8}")).weights.bandwidth_hz, 8.0);
  for (const char* bad : {"{rho: 1e-3, bandwidth_hz: 8}", "{bandwidth_hz: 50}"}) {
    SCOPED_TRACE(bad);
    try {
      (void)load_scenario(scenario_with(bad));
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), "learning.bandwidth_hz") << e.what();
    }
  }
  // An axis of gain 4 at 8 Hz would need rho = 1.6e16 with q = 1e15: named, not clamped.
  try {
    (void)load_scenario(
        scenario_with("{q: 1e15, bandwidth_hz: 8}",
                      "  - {name: Z, plant: {numerator: [2.0], denominator: [1, -0.5]}}\n"));
    ADD_FAILURE() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "learning.bandwidth_hz") << e.what();
    EXPECT_NE(std::string(e.what()).find("axis Z"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace akfilc

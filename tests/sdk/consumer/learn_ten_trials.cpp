// Ten trials of the paper's X axis (spec section 2: a = 0.9324, b = 0.000691, 1 %/trial gain
// wear) learned with the installed core alone: the per-sample filters during each trial, then
// one learning step (learn_trial) between trials. Prints each trial's MAE; exits 1 unless the
// tenth trial tracks at least ten times better than the first.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/learning/trial_learning.hpp>

int main() {
  using namespace akfilc;
  constexpr int kSamples = 200;
  constexpr double kA = 0.9324, kB = 0.000691;
  ArxModel nominal;
  nominal.a[0] = kA;
  nominal.b[0] = kB;
  Eigen::VectorXd r(kSamples + 1);
  for (int k = 0; k <= kSamples; ++k) {
    const double h = static_cast<double>(k) / kSamples;
    r(k) = 0.2 * std::sin(2 * std::numbers::pi * h + std::numbers::pi);
  }
  const double x0 = 0.0;
  AxisLearner learner(nominal, x0, r.tail(kSamples), LearnerConfig{});
  AxisEstimator estimator(nominal, x0, ParameterFilterConfig{}, StateFilterConfig{});
  double first = 0.0, last = 0.0;
  for (int i = 0; i < 10; ++i) {
    const double b = kB * (1.0 - 0.01 * i);  // the machine wears: not the learner's model
    const Eigen::VectorXd u = learner.input();
    Eigen::VectorXd y(kSamples + 1), yf(kSamples + 1);
    y(0) = yf(0) = x0;
    estimator.begin_trial(learner.prior(), y(0));
    for (int k = 0; k < kSamples; ++k) {
      y(k + 1) = kA * y(k) + b * u(k);
      yf(k + 1) = estimator.step(u(k), y(k + 1));
    }
    FilterSnapshot end;
    estimator.save(end);
    const TrialRecord record{r, y, yf, nullptr, u, end, true};
    const TrialLearning t = learn_trial(learner, record, TrialStepConfig{});
    std::printf("trial %d: MAE %.3e m%s\n", i, t.error.mae, t.learned ? "" : " (not learned)");
    if (i == 0) first = t.error.mae;
    last = t.error.mae;
  }
  return last * 10.0 <= first ? 0 : 1;
}

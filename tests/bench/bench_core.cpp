// Speed of the per-sample filter and of the between-trial update (numbers for the closing note;
// no timing assertions in tests). Run: build/tests/bench/bench_core
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/ilc_law.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/learning/within_trial.hpp>
#include <akfilc/plant/plant.hpp>

using namespace akfilc;

namespace {

struct Data {
  std::vector<double> u, y;
};

Data trial_data(int n) {
  AxisPlant plant(paper_axis(0, true), 1, 0);
  Data d;
  d.y.push_back(plant.begin_trial(5).measured);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ud(-2.0, 2.0);
  for (int k = 0; k < n; ++k) {
    d.u.push_back(ud(rng));
    d.y.push_back(plant.step(d.u.back()).measured);
  }
  return d;
}

ArxModel paper_x() {
  return ArxModel::from_transfer_function(TransferFunction::first_order(0.000691, 0.9324), 0, 1, 1);
}

// One parameter-filter step (spec 5a), ARX(1,1): the cost per axis per sample.
void BM_ParameterFilterStep(benchmark::State& state) {
  const Data d = trial_data(4096);
  const ArxModel nom = paper_x();
  ArxParameterFilter<3> f(nom, {});
  Eigen::Vector3d theta;
  nom.to_theta(theta.data());
  f.begin_trial(theta, d.y[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.step(d.u[k], d.y[k + 1]));
    if (++k == d.u.size()) {
      k = 0;
      f.begin_trial(f.theta(), d.y[0]);
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ParameterFilterStep);

// The same through the run-time-order facade, and the whole per-sample estimator (parameter +
// state filter), as the loop thread calls it.
void BM_ParameterFilterFacadeStep(benchmark::State& state) {
  const Data d = trial_data(4096);
  const ArxModel nom = ArxModel::from_transfer_function(
      TransferFunction::first_order(0.000691, 0.9324), 0, static_cast<int>(state.range(0)),
      static_cast<int>(state.range(1)));
  ParameterFilter f(nom, {});
  f.begin_trial(nom, d.y[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.step(d.u[k], d.y[k + 1]));
    if (++k == d.u.size()) {
      k = 0;
      f.begin_trial(f.model(), d.y[0]);
    }
  }
}
BENCHMARK(BM_ParameterFilterFacadeStep)->Args({1, 1})->Args({2, 2})->Args({3, 2})->Args({3, 3});

void BM_AxisEstimatorStep(benchmark::State& state) {
  const Data d = trial_data(4096);
  const ArxModel nom = paper_x();
  AxisEstimator est(nom, 0.0, {}, {});
  est.begin_trial(nom, d.y[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.step(d.u[k], d.y[k + 1]));
    if (++k == d.u.size()) {
      k = 0;
      est.begin_trial(est.model(), d.y[0]);
    }
  }
}
BENCHMARK(BM_AxisEstimatorStep);

// The estimator step plus the within-trial correction (spec 9) of the next input: what the
// correction adds to a tick per axis, against BM_AxisEstimatorStep.
void BM_AxisEstimatorStepWithCorrection(benchmark::State& state) {
  const Data d = trial_data(4096);
  const ArxModel nom = paper_x();
  AxisEstimator est(nom, 0.0, {}, {});
  est.begin_trial(nom, d.y[0]);
  WithinTrialCorrection c;
  CorrectionPlan plan;
  plan.gain = 0.6;
  plan.clip = 0.2;
  c.begin_trial(plan, 2.0);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.step(d.u[k], d.y[k + 1]));
    benchmark::DoNotOptimize(
        c.input(static_cast<int>(k), d.u[k], d.y[k + 1], 0.0, true, est.parameter_filter()));
    if (++k == d.u.size()) {
      k = 0;
      est.begin_trial(est.model(), d.y[0]);
      c.begin_trial(plan, 2.0);
    }
  }
}
BENCHMARK(BM_AxisEstimatorStepWithCorrection);

Eigen::VectorXd smooth_error(int n) {
  Eigen::VectorXd e(n);
  for (int k = 0; k < n; ++k) e(k) = 1e-3 * std::sin(2 * M_PI * k / n) + 1e-5 * std::cos(0.7 * k);
  return e;
}

// The ILC update of one axis (spec 6): e~ by two simulations, then the solve.
void BM_IlcUpdate(benchmark::State& state, SolverKind kind) {
  const int n = static_cast<int>(state.range(0));
  const ArxModel cur = paper_x();
  ArxModel next = cur;
  next.b[0] *= 0.99;
  next.set_offset(5e-5);
  IlcLaw law({1000, 1e-3}, kind);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(n, 0.1);
  const Eigen::VectorXd e = smooth_error(n);
  for (auto _ : state) benchmark::DoNotOptimize(law.update(cur, next, 0.0, u, e).data());
  state.SetComplexityN(n);
}
BENCHMARK_CAPTURE(BM_IlcUpdate, riccati, SolverKind::riccati)
    ->Arg(200)
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(5000)
    ->Arg(20000)
    ->Arg(100000)
    ->Unit(benchmark::kMicrosecond)
    ->Complexity(benchmark::oN);
BENCHMARK_CAPTURE(BM_IlcUpdate, dense, SolverKind::dense)
    ->Arg(200)
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(5000)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Complexity(benchmark::oNCubed);

// One between-trial step of one axis with auto (spec 5c, 6 and 10): the predictor's update and
// scores, the law, and the plans of the candidates auto did not choose (what its tracking score
// needs); compare with BM_IlcUpdate, the law alone.
void BM_AxisLearnerAuto(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const ArxModel m = paper_x();
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(n, 0.1);
  AxisLearner learner(m, 0.0, r, LearnerConfig{});
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(n, 0.1);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(n + 1, 0.05);
  const Eigen::VectorXd e = smooth_error(n);
  TrialEstimate est{m, Eigen::MatrixXd::Identity(3, 3) * 1e-14};
  const TrialSignals signals{u, y, 0.0, nullptr};
  int i = 0;
  for (auto _ : state) {
    est.model.b[0] = 0.000691 * (1.0 - 1e-4 * (i++ % 100));  // a wearing plant
    learner.set_input(learner.input().size() == n ? learner.input() : u);
    benchmark::DoNotOptimize(learner.learn(e, est, &signals).error.norm);
  }
}
BENCHMARK(BM_AxisLearnerAuto)->Arg(200)->Arg(2000)->Unit(benchmark::kMicrosecond);

// The solver alone, for the second-order model (state dimension 2).
void BM_RiccatiSolveSecondOrder(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const ArxModel m = ArxModel::from_transfer_function(
      TransferFunction({0.002, 0.001}, {1.0, -1.5, 0.56}), 0, 2, 2);
  RiccatiSolver s;
  const Eigen::VectorXd e = smooth_error(n);
  Eigen::VectorXd du;
  for (auto _ : state) {
    s.solve(m, {1000, 1e-3}, e, du);
    benchmark::DoNotOptimize(du.data());
  }
}
BENCHMARK(BM_RiccatiSolveSecondOrder)->Arg(200)->Arg(100000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

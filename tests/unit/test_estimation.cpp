#include <cmath>
#include <mutex>
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/estimation/state_filter.hpp>
#include <akfilc/plant/plant.hpp>

using namespace akfilc;

namespace {

// A pseudo-random binary sequence of +-amplitude with random hold times of 1..8 samples: rich
// in low and high frequencies, so that gain, pole and offset are all identifiable.
std::vector<double> prbs(int n, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> hold(1, 8);
  std::vector<double> u;
  double level = amplitude;
  while (static_cast<int>(u.size()) < n) {
    for (int h = hold(rng); h > 0 && static_cast<int>(u.size()) < n; --h) u.push_back(level);
    level = -level;
  }
  return u;
}

ArxModel nominal_of(const AxisPlantConfig& c) {
  return ArxModel::from_transfer_function(c.tf, 0.0, 1, 1);
}

}  // namespace

TEST(ParameterFilter, RecoversGainPoleAndOffsetOfAPrbsTrialToOnePerMille) {
  for (int axis = 0; axis < 2; ++axis) {
    AxisPlantConfig c =
        paper_axis(axis, false);  // paper noise: 2 um process, 5 um sensor, 1 um encoder
    c.offset = 5e-3;
    AxisPlant plant(c, 42, axis);
    // The filter starts 10 % off in a and b, and with no idea of the offset.
    ArxModel start = nominal_of(c);
    start.a[0] *= 0.9;
    start.b[0] *= 1.1;
    ParameterFilter f(start, {});
    const int n = 3000;
    const auto u = prbs(n, 2.0, 9);
    const PlantSample s0 = plant.begin_trial(0);
    f.begin_trial(start, s0.measured);
    for (int k = 0; k < n; ++k) f.step(u[k], plant.step(u[k]).measured);
    const ArxModel m = f.model();
    const auto truth = plant.parameters(0);
    EXPECT_NEAR(m.a[0], truth.a[0], 1e-3 * truth.a[0]) << "axis " << axis;
    EXPECT_NEAR(m.b[0], truth.b[0], 1e-3 * truth.b[0]) << "axis " << axis;
    EXPECT_NEAR(m.offset(), c.offset, 1e-3 * c.offset) << "axis " << axis;
    EXPECT_EQ(f.stats().updates, n);
  }
}

TEST(ParameterFilter, ExcitationGateSkipsSamplesWithoutInput) {
  // Trial 0 has u = 0: the spec measured that updating on pure encoder noise drags a from 0.93 to
  // 0.62. With the gate (u_gate = 0) nothing moves.
  AxisPlantConfig c = paper_axis(0, false);
  AxisPlant plant(c, 1, 0);
  const ArxModel nom = nominal_of(c);
  ParameterFilter f(nom, {});
  f.begin_trial(nom, plant.begin_trial(0).measured);
  for (int k = 0; k < 200; ++k) f.step(0.0, plant.step(0.0).measured);
  EXPECT_EQ(f.stats().updates, 0);
  EXPECT_EQ(f.stats().gated, 200);
  EXPECT_DOUBLE_EQ(f.model().a[0], nom.a[0]);
}

TEST(ParameterFilter, InvalidSamplesAreSkippedWhileTheyAreInTheRegressor) {
  AxisPlantConfig c = paper_axis(0, false);
  const ArxModel nom = ArxModel::from_transfer_function(c.tf, 0.0, 2, 1);  // na = 2: y(k), y(k-1)
  ParameterFilter f(nom, {});
  f.begin_trial(nom, 0.0);
  f.step(1.0, 0.001);
  f.step(1.0, 0.002, /*valid=*/false);  // y(2) lost
  f.step(1.0, 0.003);                   // regressor holds y(2): skipped
  f.step(1.0, 0.004);                   // regressor holds y(3), y(2): skipped
  f.step(1.0, 0.005);                   // y(4), y(3): fine
  EXPECT_EQ(f.stats().invalid, 3);
  EXPECT_EQ(f.stats().updates, 2);
}

TEST(ParameterFilter, CovarianceStaysSymmetricPositiveDefinite) {
  AxisPlantConfig c = paper_axis(1, true);
  AxisPlant plant(c, 3, 1);
  const ArxModel nom = nominal_of(c);
  ParameterFilter f(nom, {});
  const auto u = prbs(200, 1.0, 4);
  for (int trial = 0; trial < 30; ++trial) {
    f.begin_trial(f.model(), plant.begin_trial(trial).measured);
    for (int k = 0; k < 200; ++k) f.step(u[k], plant.step(u[k]).measured);
    const Eigen::MatrixXd P = f.covariance_matrix();
    EXPECT_LT((P - P.transpose()).norm(), 1e-12 * P.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(), 0.0);
  }
}

TEST(ParameterFilter, QthStaysInsideItsClip) {
  AxisPlantConfig c = paper_axis(0, true);
  AxisPlant plant(c, 3, 0);
  const ArxModel nom = nominal_of(c);
  const ParameterFilterConfig cfg;
  ParameterFilter f(nom, cfg);
  const auto u = prbs(200, 5.0, 4);
  f.begin_trial(nom, plant.begin_trial(10).measured);
  for (int k = 0; k < 200; ++k) f.step(u[k], plant.step(u[k]).measured);
  const Eigen::VectorXd q = f.qth_vector();
  const double scale[3] = {0.9324, 0.000691, (1 - 0.9324) * 1e-3};
  for (int j = 0; j < 3; ++j) {
    EXPECT_GE(std::sqrt(q(j)), cfg.qth_std_min * scale[j] * (1 - 1e-12));
    EXPECT_LE(std::sqrt(q(j)), cfg.qth_std_max * scale[j] * (1 + 1e-12));
  }
}

TEST(ParameterFilter, StepAllocatesNothing) {
  AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER();
  AxisPlantConfig c = paper_axis(0, true);
  AxisPlant plant(c, 5, 0);
  const auto u = prbs(1000, 1.0, 2);
  std::vector<double> y(1001);
  y[0] = plant.begin_trial(3).measured;
  for (int k = 0; k < 1000; ++k) y[k + 1] = plant.step(u[k]).measured;
  for (int na = 1; na <= 3; ++na) {
    for (int nb = 1; nb <= 3; ++nb) {
      const ArxModel nom = ArxModel::from_transfer_function(c.tf, 0.0, na, nb);
      ParameterFilter f(nom, {});
      AxisEstimator est(nom, 0.0, {}, {});
      f.begin_trial(nom, y[0]);
      est.begin_trial(nom, y[0]);
      std::size_t count = 0;
      {
        akfilc::test::AllocationCounter counter;
        for (int k = 0; k < 1000; ++k) {
          f.step(u[k], y[k + 1], k % 97 != 0);
          est.step(u[k], y[k + 1], k % 89 != 0);
        }
        count = counter.count();
      }
      EXPECT_EQ(count, 0U) << "ARX(" << na << "," << nb << ")";
      EXPECT_GT(f.stats().updates, 900);
    }
  }
}

TEST(AllocationCounter, CountsWhatAllocates) {
  AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER();
  // The counter itself must be able to fail: an Eigen dynamic vector and a std::vector allocate.
  akfilc::test::AllocationCounter counter;
  Eigen::VectorXd v(100);
  v.setZero();
  std::vector<int> w(10);
  EXPECT_GE(counter.count(), 2U);
}

TEST(AllocationCounter, CountsMutexLocksOnAnArmedThread) {
  AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER();
  akfilc::test::reset_thread_counts();
  std::mutex m;
  akfilc::test::arm_this_thread();
  m.lock();
  m.unlock();
  akfilc::test::disarm_this_thread();
  m.lock();  // not counted
  m.unlock();
  EXPECT_EQ(akfilc::test::thread_mutex_locks(), 1U);
}

TEST(StateFilter, FilteredOutputIsCloserToTheTruePositionThanTheMeasurement) {
  AxisPlantConfig c = paper_axis(1, false);
  c.noise.measurement_std = 20e-6;  // make the sensor noise dominate
  AxisPlant plant(c, 8, 1);
  const ArxModel nom = nominal_of(c);
  StateFilter sf;
  const auto u = prbs(2000, 1.0, 3);
  sf.begin_trial(nom, c.x0);
  plant.begin_trial(0);
  double err_meas = 0.0;
  double err_filt = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const PlantSample s = plant.step(u[k]);
    const double yf = sf.step(u[k], s.measured);
    err_meas += std::pow(s.measured - s.position, 2);
    err_filt += std::pow(yf - s.position, 2);
  }
  EXPECT_LT(err_filt, 0.6 * err_meas) << "filtered rms " << std::sqrt(err_filt / 2000)
                                      << " measured rms " << std::sqrt(err_meas / 2000);
  EXPECT_GT(sf.gain(), 0.0);
  EXPECT_LT(sf.gain(), 0.9);
}

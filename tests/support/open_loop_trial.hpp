#pragma once
// One uncorrected trial of a simulated axis for the structure check's tests: an ARX plant driven
// by a smooth input, with white measurement noise, and optionally what the model lacks (an
// input delay of whole samples, or an actuator lag ua(k) = c ua(k-1) + (1 - c) u(k)).

#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Core>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc::test {

struct OpenLoopTrial {
  Eigen::VectorXd y;  ///< y(0..N)
  Eigen::VectorXd u;  ///< u(0..N-1)
};

struct Unmodelled {
  int delay = 0;     ///< samples
  double lag = 0.0;  ///< c of the actuator lag (0: none)
};

inline OpenLoopTrial open_loop_trial(const ArxModel& plant, double amplitude, double noise_std,
                                     unsigned seed, Unmodelled extra = {}, int N = 200) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_std);
  OpenLoopTrial t{Eigen::VectorXd::Zero(N + 1), Eigen::VectorXd::Zero(N)};
  Eigen::VectorXd x = Eigen::VectorXd::Zero(N + 1);  // the noise-free output
  Eigen::VectorXd ua = Eigen::VectorXd::Zero(N);     // what the plant's input really was
  for (int k = 0; k < N; ++k) {
    const double s = 2.0 * std::numbers::pi * k / N;
    t.u(k) = amplitude * (std::sin(s) + 0.3 * std::sin(3.0 * s));
    const double prev = k > 0 ? ua(k - 1) : 0.0;
    ua(k) = extra.lag * prev + (1.0 - extra.lag) * t.u(k);
  }
  for (int k = 0; k < N; ++k) {
    double next = plant.gamma;
    for (int j = 0; j < plant.na; ++j) next += plant.a[j] * (k - j >= 0 ? x(k - j) : 0.0);
    for (int j = 0; j < plant.nb; ++j) {
      const int i = k - j - extra.delay;
      next += plant.b[j] * (i >= 0 ? ua(i) : 0.0);
    }
    x(k + 1) = next;
  }
  for (int k = 0; k <= N; ++k) t.y(k) = x(k) + noise(rng);
  return t;
}

}  // namespace akfilc::test

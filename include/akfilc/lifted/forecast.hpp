#pragma once
// The next trial's plant as the learning law uses it (spec 5c and 6): a model to plan with, and
// the response the next trial's plant is predicted to give an input,
//
//     y^_{i+1}(u) = (1 + k) (G^ u + d^) - k (G^_prev u + d^_prev),
//
// k = 0 for a model predicted in parameter space (hold, trend), k = 1 for the response trend,
// which extrapolates the last two estimates' difference one trial on in the output domain, where
// a higher-order model is identified well even when its coefficients are not.

#include <Eigen/Core>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

struct Forecast {
  ArxModel model;              ///< G^_{i+1}: what the law solves with, the filter's next prior
  ArxModel previous;           ///< G^_prev: the estimate the response is extrapolated from
  double extrapolation = 0.0;  ///< k
};

/// y^_{i+1}(u) of the header, samples 1..N.
inline Eigen::VectorXd forecast_response(const Forecast& f, double x0, const Eigen::VectorXd& u) {
  Eigen::VectorXd y = simulate(f.model, x0, u);
  if (f.extrapolation != 0.0) y += f.extrapolation * (y - simulate(f.previous, x0, u));
  return y;
}

}  // namespace akfilc

#include <akfilc/estimation/axis_estimator.hpp>

namespace akfilc {

AxisEstimator::AxisEstimator(const ArxModel& nominal, double x0,
                             const ParameterFilterConfig& filter,
                             const StateFilterConfig& state_filter)
    : x0_(x0), parameters_(nominal, filter), state_(state_filter) {}

void AxisEstimator::begin_trial(const ArxModel& prior, double y0, bool y0_valid) {
  parameters_.begin_trial(prior, y0, y0_valid);
  state_.begin_trial(prior, x0_);
}

TrialEstimate AxisEstimator::estimate() const {
  return {parameters_.model(), parameters_.covariance_matrix()};
}

}  // namespace akfilc

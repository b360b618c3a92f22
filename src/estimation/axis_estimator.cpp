#include <akfilc/estimation/axis_estimator.hpp>

namespace akfilc {

AxisEstimator::AxisEstimator(const ArxModel& nominal, double x0,
                             const ParameterFilterConfig& filter,
                             const StateFilterConfig& state_filter)
    : nominal_(nominal),
      x0_(x0),
      filter_config_(filter),
      state_filter_config_(state_filter),
      parameters_(nominal, filter),
      state_(state_filter) {}

void AxisEstimator::begin_trial(const ArxModel& prior, double y0, bool y0_valid) {
  parameters_.begin_trial(prior, y0, y0_valid);
  state_.begin_trial(prior, x0_);
}

TrialEstimate AxisEstimator::estimate() const {
  return {parameters_.model(), parameters_.covariance_matrix()};
}

void AxisEstimator::save(FilterSnapshot& out) const noexcept {
  out.na = parameters_.na();
  out.nb = parameters_.nb();
  parameters_.write_state(out.raw.data());
  out.qx = state_.qx();
  out.rx = state_.rx();
  out.updates = parameters_.stats().updates;
}

void AxisEstimator::restore(const FilterSnapshot& in) noexcept {
  parameters_.read_state(in.raw.data());
  state_.set_covariances(in.qx, in.rx);
}

void AxisEstimator::reset() noexcept {
  // Fixed-size filters: assigning fresh ones allocates nothing.
  parameters_ = ParameterFilter(nominal_, filter_config_);
  state_ = StateFilter(state_filter_config_);
}

}  // namespace akfilc

#pragma once
// Everything that runs per sample for one axis (spec 5a and 5b): the parameter filter, and the
// state filter on its current estimate. This is what the real-time loop calls each tick:
// step() is allocation-free.

#include <akfilc/estimation/filter_snapshot.hpp>
#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/estimation/predictor.hpp>
#include <akfilc/estimation/state_filter.hpp>

namespace akfilc {

class AxisEstimator {
 public:
  AxisEstimator(const ArxModel& nominal, double x0, const ParameterFilterConfig& filter,
                const StateFilterConfig& state_filter);

  /// Start of a trial at the predicted model; y0 is the homed sample y(0).
  void begin_trial(const ArxModel& prior, double y0, bool y0_valid = true);
  /// u(k) was applied and y(k+1) measured (valid = false: lost or rejected). Returns the
  /// filtered output y^(k+1).
  double step(double u_k, double y_k1, bool valid = true) {
    parameters_.step(u_k, y_k1, valid);
    state_.set_model(parameters_.model());
    return state_.step(u_k, y_k1, valid);
  }

  ArxModel model() const { return parameters_.model(); }
  /// The end-of-trial estimate for the predictor (allocates: call it between trials).
  TrialEstimate estimate() const;
  const ParameterFilter& parameter_filter() const { return parameters_; }
  const StateFilter& state_filter() const { return state_; }
  /// The filters' state now (no allocation: the loop saves it at a trial's start and end).
  void save(FilterSnapshot& out) const noexcept;
  /// Back to a saved state (no allocation), e.g. the trial-start state of a trial not learned.
  void restore(const FilterSnapshot& in) noexcept;
  /// Back to the nominal model and the initial covariances, as constructed (no allocation).
  void reset() noexcept;

  /// For restoring persisted state (read_state, set_covariances).
  ParameterFilter& parameter_filter() { return parameters_; }
  StateFilter& state_filter() { return state_; }

 private:
  ArxModel nominal_;
  double x0_;
  ParameterFilterConfig filter_config_;
  StateFilterConfig state_filter_config_;
  ParameterFilter parameters_;
  StateFilter state_;
};

}  // namespace akfilc

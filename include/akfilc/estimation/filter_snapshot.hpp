#pragma once
// The state of one axis's per-sample filters (spec 5a, 5b) at one instant: what the loop saves at
// a trial's start (to put back if the trial is not learned from) and at its end (the estimate the
// learner plans with), and what the learned state persists. Fixed size, so that saving and
// restoring it in the real-time loop never allocates.

#include <array>
#include <vector>

#include <akfilc/estimation/predictor.hpp>
#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

class FilterSnapshot {
 public:
  /// The parameter filter's raw layout (ArxParameterFilter::write_state): theta, P
  /// (column-major), Qth, Reps; sized for the largest orders.
  static constexpr int kMaxRaw = kMaxParams + kMaxParams * kMaxParams + kMaxParams + 1;

  int na = 1;
  int nb = 1;
  std::array<double, kMaxRaw> raw{};
  double qx = 0.0;   ///< the state filter's adapted process covariance
  double rx = 0.0;   ///< ... and measurement covariance
  long updates = 0;  ///< samples of the trial that updated theta

  int parameter_count() const noexcept { return na + nb + 1; }
  int raw_size() const noexcept {
    const int np = parameter_count();
    return np + np * np + np + 1;
  }
  /// theta as a model.
  ArxModel model() const noexcept { return ArxModel::from_theta(na, nb, raw.data()); }
  /// The standard deviation of theta_p (the square root of P's diagonal, floored at 0).
  double theta_std(int p) const noexcept;
  /// theta and P for the predictor (allocates: the learner's side only).
  TrialEstimate estimate() const;

  /// The persisted arrays: "filter" (the raw layout) and "state_filter" ({qx, rx}).
  std::vector<double> parameter_state() const;
  std::vector<double> state_filter_state() const { return {qx, rx}; }
  /// Throws std::invalid_argument when an array does not fit these orders.
  void set_persisted(const std::vector<double>& filter, const std::vector<double>& state_filter);
};

}  // namespace akfilc

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <akfilc/learning/missing_samples.hpp>
#include <akfilc/learning/trial_learning.hpp>

namespace akfilc {

ErrorStats trial_error(const Eigen::VectorXd& reference, const Eigen::VectorXd& measured,
                       const std::uint8_t* valid, int* valid_samples) {
  const Eigen::Index N = measured.size() - 1;
  const Eigen::VectorXd e = reference.tail(N) - measured.tail(N);
  if (valid == nullptr) {
    if (valid_samples != nullptr) *valid_samples = static_cast<int>(N);
    return error_stats(e);
  }
  std::vector<double> kept;
  kept.reserve(static_cast<std::size_t>(N));
  for (Eigen::Index k = 0; k < N; ++k) {
    if (valid[k + 1] != 0) kept.push_back(e(k));
  }
  if (valid_samples != nullptr) *valid_samples = static_cast<int>(kept.size());
  if (kept.empty()) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    return {kNaN, kNaN, kNaN, kNaN};
  }
  return error_stats(
      Eigen::Map<const Eigen::VectorXd>(kept.data(), static_cast<Eigen::Index>(kept.size())));
}

namespace {

/// r - y over the samples the correction can act on, y(s+1)..y(N): before them the error is the
/// homed start against the sensor's drift, which no input changes and the guard must not judge.
ErrorStats corrected_window_error(const TrialRecord& record, int start_sample) {
  const Eigen::Index N = record.measured.size() - 1;
  const Eigen::Index s = std::clamp<Eigen::Index>(start_sample, 0, N - 1);
  return trial_error(record.reference.tail(N + 1 - s), record.measured.tail(N + 1 - s),
                     record.valid == nullptr ? nullptr : record.valid + s);
}

}  // namespace

TrialLearning learn_trial(AxisLearner& learner, const TrialRecord& record,
                          const TrialStepConfig& config, const std::optional<GivenModels>& given) {
  TrialLearning out;
  out.error = trial_error(record.reference, record.measured, record.valid, &out.valid_samples);
  out.plan = learner.planner().plan();
  if (!record.learnable) return out;
  const Eigen::Index N = record.applied.size();
  const Eigen::VectorXd& source =
      config.error_source == ErrorSource::filtered ? record.filtered : record.measured;
  Eigen::VectorXd e = record.reference.tail(N) - source.tail(N);
  // Learn only from valid samples, without a notch where one is missing.
  if (record.valid != nullptr) bridge_invalid_samples(e, record.valid + 1);
  // What the correction did, on the trial's model: e without it is e + G^_i (applied - u_ff).
  CorrectionReport effect = record.correction ? *record.correction : CorrectionReport{};
  const Eigen::VectorXd u_ff = learner.input();
  // The law learns from what the plant received, whatever clamped it.
  learner.set_input(record.applied);
  if (given) {
    out.outcome = learner.learn_with_models(e, given->current, given->next);
  } else {
    std::optional<TrialEstimate> estimate;
    if (static_cast<double>(record.filter_end.updates) >=
        config.min_update_fraction * static_cast<double>(N))
      estimate = record.filter_end.estimate();
    const TrialSignals signals{record.applied, record.measured, learner.x0(), record.valid};
    out.outcome = learner.learn(e, estimate, &signals);
  }
  out.learned = true;
  // The correction's structure check, on open-loop data only.
  if (effect.active == 0) learner.judge_structure(record.measured, record.applied, record.valid);
  if (!out.outcome.diverged) {
    const int s = std::clamp(learner.planner().start_sample(), 0, static_cast<int>(N) - 1);
    const ErrorStats judged = corrected_window_error(record, s);
    const Eigen::Index n = N - s;
    if (effect.active > 0 && u_ff.size() == N && e.tail(n).norm() > 0.0) {
      const ArxModel& m = out.outcome.current;
      const Eigen::VectorXd without = e + apply_lifted(m, record.applied - u_ff);
      // In the guard's measure (r - y over the valid samples), which e (bridged, maybe the
      // filtered output) only approximates.
      effect.uncorrected_norm = without.tail(n).norm() * judged.norm / e.tail(n).norm();
    }
    out.plan = learner.plan_correction(judged, effect, out.outcome.next);
  }
  return out;
}

}  // namespace akfilc

#pragma once
// One trial-learning step of one axis, shared by the daemon's learner and the offline
// experiment: the trial's record in, the next trial's input out (spec 5c, 6, 7).
//
//   e_i     = r - y_i          (or r - y^_i, the filtered output: ErrorSource)
//   e_i(k)  bridged where y(k) was lost or rejected (missing_samples.hpp)
//   G^_i    = the parameter filter's end-of-trial estimate, if it updated on enough samples
//   u_{i+1} = AxisLearner::learn(e_i, G^_i)   applied to the input the plant really received
//             (with the within-trial correction: u_ff plus the correction, spec section 9),
//             then the next trial's correction planned on G^_{i+1} (within_trial.hpp)
//
// The error statistics reported are of the measured output over the valid samples only.

#include <cstdint>
#include <optional>

#include <Eigen/Core>

#include <akfilc/estimation/filter_snapshot.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/learning/error_source.hpp>

namespace akfilc {

struct TrialStepConfig {
  ErrorSource error_source = ErrorSource::measured;
  /// The filter's estimate is used only if it updated on at least this fraction of N samples.
  double min_update_fraction = 0.25;
};

/// What one axis did in one trial, k = 0..N (applied: k = 0..N-1).
struct TrialRecord {
  const Eigen::VectorXd& reference;     ///< r
  const Eigen::VectorXd& measured;      ///< y
  const Eigen::VectorXd& filtered;      ///< y^
  const std::uint8_t* valid = nullptr;  ///< 0: y(k) lost or rejected; nullptr: all valid
  const Eigen::VectorXd& applied;       ///< the input the plant received (after clamping)
  const FilterSnapshot& filter_end;     ///< the filters at the trial's end
  bool learnable = true;                ///< false: too many bad samples, the input is kept
  /// What the within-trial correction did (nullptr: it was not run).
  const CorrectionReport* correction = nullptr;
};

/// The models an oracle hands the law instead of the estimate (the experiment's yardstick).
struct GivenModels {
  ArxModel current;
  ArxModel next;
};

struct TrialLearning {
  ErrorStats error;       ///< of r - y over the valid samples (NaN when there are none)
  int valid_samples = 0;  ///< of k = 1..N
  bool learned = false;   ///< the learner planned u_{i+1} from this trial
  LearnOutcome outcome;   ///< when learned
  CorrectionPlan plan;    ///< the within-trial correction of the next trial
};

/// MAE, RMS, max and norm of r - y over k = 1..N where valid (all when valid is nullptr).
ErrorStats trial_error(const Eigen::VectorXd& reference, const Eigen::VectorXd& measured,
                       const std::uint8_t* valid, int* valid_samples = nullptr);

/// Learns trial i: on return learner.input() is u_{i+1} (unchanged when not learned).
TrialLearning learn_trial(AxisLearner& learner, const TrialRecord& record,
                          const TrialStepConfig& config,
                          const std::optional<GivenModels>& given = std::nullopt);

}  // namespace akfilc

#pragma once
// Everything that runs between trials for one axis: predict the next trial's model (spec 5c),
// apply the learning law (spec 6), and report the diagnostics (spec 7). This is what the
// learning thread calls after each trial; the offline experiment calls the same object.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <akfilc/estimation/predictor.hpp>
#include <akfilc/learning/candidate_tracking.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/learning/ilc_law.hpp>
#include <akfilc/learning/within_trial.hpp>

namespace akfilc {

struct LearnerConfig {
  Weights weights;
  SolverKind solver = SolverKind::riccati;
  /// false: norm-optimal ILC with the fixed nominal model (the baseline).
  bool adaptive = true;
  PredictorKind predictor = PredictorKind::automatic;
  PredictorConfig predictor_config;
  DivergenceConfig divergence;
  int contraction_iterations = 30;
  /// The within-trial correction this axis's next inputs are planned for (spec section 9).
  WithinTrialConfig within_trial;
  double period = 0.01;  ///< Ts [s], for the robustness filter's cut-off
};

struct LearnOutcome {
  ErrorStats error;       ///< of the trial just learned from
  bool monotonic = true;  ///< ||e_i|| < ||e_{i-1}||
  bool diverged = false;  ///< the divergence guard fired (learning stops)
  std::string divergence_reason;
  double contraction = 1.0;  ///< ||I - G^_{i+1} L_e||_2
  double rho = 0.0;          ///< the input-change weight of the law (learning_bandwidth.hpp)
  double solve_seconds = 0.0;
  ArxModel current;  ///< G^_i: the model of the trial just run
  ArxModel next;     ///< G^_{i+1}: the model the next input was planned with
  std::string predictor;
  /// auto's scores per candidate (Predictor::scores(); NaN for hold, trend, the baseline).
  std::array<double, Predictor::kCandidates> scores{};
  int guarded = 0;          ///< model-guard fallbacks so far
  std::string guard_event;  ///< why the model of this trial was replaced (empty: it was not)
};

class AxisLearner {
 public:
  /// reference: r(1..N) of the axis (it sets the divergence guard's idle error ||r - d0||).
  AxisLearner(const ArxModel& nominal, double x0, const Eigen::VectorXd& reference,
              const LearnerConfig& config);

  /// After trial i: e_i = r - y_i and, for the adaptive learner, the parameter filter's
  /// end-of-trial estimate (nullopt when the trial did not excite the filter enough to count).
  /// Computes u_{i+1} unless the guard has fired.
  /// signals: the trial's input and output, for auto's score (nullptr: not scored): the
  /// tracking each candidate's plan gave (candidate_tracking.hpp), or its output prediction.
  LearnOutcome learn(const Eigen::VectorXd& e_i, const std::optional<TrialEstimate>& estimate,
                     const TrialSignals* signals = nullptr);
  /// The same law with models given from outside (the oracle of the experiment).
  LearnOutcome learn_with_models(const Eigen::VectorXd& e_i, const ArxModel& current,
                                 const ArxModel& next);

  /// The input of the next trial (zero before any learning: u_0 = 0).
  const Eigen::VectorXd& input() const { return u_; }
  /// The model the parameter filter should start the next trial from.
  const ArxModel& prior() const { return prior_; }
  const Predictor& predictor() const { return predictor_; }
  double x0() const { return x0_; }
  bool diverged() const { return guard_.tripped(); }

  /// The learner's state as named arrays of numbers (for persistence): "input", "prior",
  /// "predictor", "guard", "within_trial", "candidate_plans" (the last two may be absent in a
  /// stored state). import_state throws std::invalid_argument for arrays that do not fit.
  std::vector<std::pair<std::string, std::vector<double>>> export_state() const;
  void import_state(const std::vector<std::pair<std::string, std::vector<double>>>& state);
  /// Replaces the next input (e.g. restored, or kept when a trial is not learned from).
  void set_input(const Eigen::VectorXd& u) { u_ = u; }

  /// After learn(): the next trial's within-trial plan from the trial's error and what its
  /// correction did; may low-pass the next input (the robustness filter, spec section 9).
  const CorrectionPlan& plan_correction(const ErrorStats& error, const CorrectionReport& report,
                                        const ArxModel& next) {
    return planner_.plan_next(error, report, next, u_);
  }
  /// An uncorrected trial's data for the correction's structure check, on the model's orders.
  void judge_structure(const Eigen::VectorXd& y, const Eigen::VectorXd& applied,
                       const std::uint8_t* valid) {
    planner_.judge_structure(y, applied, valid, nominal_.na, nominal_.nb);
  }
  const CorrectionPlanner& planner() const { return planner_; }

 private:
  LearnOutcome apply(const Eigen::VectorXd& e_i, const ArxModel& current, const Forecast& forecast,
                     const std::string& predictor);
  bool tracks() const;
  std::optional<CandidateTracking::Scores> tracking_score(const TrialEstimate& estimate,
                                                          const Eigen::VectorXd& e_i,
                                                          const TrialSignals* signals) const;

  ArxModel nominal_;
  double x0_;
  LearnerConfig cfg_;  ///< its weights.rho resolved for this axis (bandwidth_hz)
  Predictor predictor_;
  IlcLaw law_;
  DivergenceGuard guard_;
  Eigen::VectorXd u_;
  ArxModel prior_;
  CorrectionPlanner planner_;
  int current_fallbacks_ = 0;  ///< end-of-trial estimates the guard replaced
  IlcLaw scratch_law_;         ///< plans the candidates auto did not choose
  CandidateTracking tracking_;
};

}  // namespace akfilc

#pragma once
// Between trials: the parameters of the next trial, theta^_{i+1|i}, from the end-of-trial
// estimates theta^_0..theta^_i (spec 5c).
//
// Predictors work on the physical parameters p = [a_1..a_na, b_1..b_nb, o], o = gamma/(1-sum a)
// (not on gamma: gamma = (1 - a) o is curved whenever a wanders), and map back with
// gamma = (1 - sum a) o.
//   hold   p_{i+1|i} = p_i (the paper's method).
//   trend  one constant-velocity Kalman filter per parameter, state [p, p_dot] per trial,
//          measurement p_i with the filter's end-of-trial variance, white-acceleration noise.
//   auto   runs both on the same estimates and scores each one's one-trial-ahead prediction
//          error, per parameter: J = exponentially weighted mean of ((p_i - p_i|i-1)/scale)^2.
//          A parameter follows `trend` once J_trend < switch_on J_hold (after min_evidence
//          scored trials) and goes back to `hold` when J_trend > switch_off J_hold. A plant that
//          does not change gives trend only extrapolated noise (J_trend > J_hold: hold is
//          kept); a drifting one makes hold's error the drift itself (J_hold >> J_trend).
// Never plan with an unstable model (spec 5a): an unstable prediction falls back to the latest
// estimate, and that to the nominal model.

#include <string>
#include <vector>

#include <Eigen/Core>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

enum class PredictorKind { hold, trend, automatic };

/// "hold", "trend", "auto"; throws std::invalid_argument otherwise.
PredictorKind parse_predictor(const std::string& name);
std::string to_string(PredictorKind kind);

struct PredictorConfig {
  // trend (spec 5c); a, b relative to their nominal scale, the offset in metres
  double acc_std = 3e-4;           ///< white-acceleration std per trial^2, a and b
  double acc_offset_std = 1e-6;    ///< white-acceleration std per trial^2, offset [m]
  double rate0_std = 0.01;         ///< initial rate std per trial, a and b
  double rate0_offset_std = 1e-4;  ///< initial rate std per trial, offset [m]
  // auto
  double forgetting = 0.9;  ///< weight of the past in the prediction-error scores
  double switch_on = 0.5;   ///< trend when J_trend < switch_on J_hold
  double switch_off = 0.8;  ///< back to hold when J_trend > switch_off J_hold
  int min_evidence = 3;     ///< scored trials before auto may choose trend
};

/// What the parameter filter ended trial i with.
struct TrialEstimate {
  ArxModel model;
  Eigen::MatrixXd covariance;  ///< of theta = [a, b, gamma]
};

class Predictor {
 public:
  Predictor(PredictorKind kind, const ArxModel& nominal, const PredictorConfig& config = {});

  /// Takes the estimate of the trial just finished.
  void observe(const TrialEstimate& estimate);
  /// theta^_{i+1|i}, stability-guarded. Before any observation: the nominal model.
  ArxModel predict() const { return prediction_; }
  /// The latest estimate (hold's prediction), or the nominal model before any.
  const ArxModel& current() const { return current_; }

  PredictorKind kind() const { return kind_; }
  /// Per physical parameter: true when its prediction comes from the trend filter.
  const std::vector<bool>& uses_trend() const { return use_trend_; }
  /// Short label for status output: "hold", "trend", or for auto e.g. "auto(b,o)".
  std::string describe() const;
  /// Prediction-error scores of auto, per parameter (relative to the scale, squared).
  const std::vector<double>& score_hold() const { return j_hold_; }
  const std::vector<double>& score_trend() const { return j_trend_; }
  /// The trend filters' rate estimates, per parameter (per trial).
  std::vector<double> rates() const;
  /// Times the stability guard replaced an unstable prediction.
  int guarded() const { return guarded_; }
  int observations() const { return observations_; }

  /// Everything the predictor has learned, as numbers (for persistence); import_state throws
  /// std::invalid_argument when the size does not fit this predictor's orders.
  std::vector<double> export_state() const;
  void import_state(const std::vector<double>& state);

 private:
  Eigen::VectorXd physical(const ArxModel& m) const;
  ArxModel from_physical(const Eigen::VectorXd& p) const;
  void update_prediction();

  PredictorKind kind_;
  ArxModel nominal_;
  PredictorConfig cfg_;
  int np_;
  Eigen::VectorXd scale_;
  ArxModel current_;
  ArxModel prediction_;
  // trend: per parameter, state [p, rate] and its 2 x 2 covariance
  std::vector<Eigen::Vector2d> x_;
  std::vector<Eigen::Matrix2d> P_;
  Eigen::VectorXd hold_pred_;
  Eigen::VectorXd trend_pred_;
  std::vector<double> j_hold_;
  std::vector<double> j_trend_;
  std::vector<bool> use_trend_;
  double weight_sum_ = 0.0;
  int scored_ = 0;
  int observations_ = 0;
  int guarded_ = 0;
};

}  // namespace akfilc

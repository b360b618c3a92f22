#pragma once
// Between trials: the parameters of the next trial, theta^_{i+1|i}, from the end-of-trial
// estimates theta^_0..theta^_i (spec 5c and 10).
//
// The predictor works on three quantities that mean the same at every model order and that the
// filter identifies well: p = [rho, beta, o], the pole scale rho (a_1 when na = 1, else the
// largest pole magnitude), the gain beta = B(1) = sum b, and the offset o = gamma / (1 - sum a).
// The next model keeps the latest estimate's shape and rescales it:
//     a_j <- a_j (rho'/rho)^j   (every pole scaled by rho'/rho),   b_j <- b_j beta'/beta,
//     gamma = (1 - sum a) o'.
// With na = nb = 1 this is exactly the spec's trend over [a, b, o].
//   hold   p_{i+1|i} = p_i (the paper's method).
//   trend  one constant-velocity Kalman filter per quantity, state [p, p_dot] per trial,
//          measurement p_i with the filter's end-of-trial variance, white-acceleration noise.
//   response  (auto's fifth candidate) the latest estimate to plan with, and its response
//          extrapolated one trial on from the last two estimates in the output domain
//          (forecast.hpp): on higher-order axes, whose coefficients and so [rho, beta, o] are
//          poorly identified one by one, the response to the trial's input is identified well.
//   auto   five candidates: hold, trend of the offset only, of gain and offset, of all three,
//          and the response trend.
//          Each is scored by the tracking its plan gave the trial that followed, as the
//          learner measures it (candidate_tracking.hpp: J = exponentially weighted mean square
//          of the error the candidate's plan would have left). Where the learner has no such
//          score (the plant did not receive the plan), by how well its predicted model
//          explained that trial: the recorded input replayed through the candidate's model, as
//          the law uses it (incrementally, from the trial before), against the recorded output
//          (the mean square of y - y^). A more extrapolating candidate
//          takes over when J < switch_on J_current, a less extrapolating one when
//          J < J_current / switch_off, after min_evidence scored trials. A plant that does not
//          change gives the trends only extrapolated noise; a drifting one makes hold's output
//          error the drift itself.
// The model guard (model_guard.hpp) checks every prediction: a prediction that fails falls back
// to the latest estimate, and that to the nominal model; the fallbacks are counted.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <akfilc/estimation/model_guard.hpp>
#include <akfilc/lifted/arx_model.hpp>
#include <akfilc/lifted/forecast.hpp>

namespace akfilc {

enum class PredictorKind { hold, trend, automatic };

/// "hold", "trend", "auto"; throws std::invalid_argument otherwise.
PredictorKind parse_predictor(const std::string& name);
std::string to_string(PredictorKind kind);

struct PredictorConfig {
  // trend (spec 5c); rho and beta relative to their nominal scale, the offset in metres
  double acc_std = 3e-4;           ///< white-acceleration std per trial^2, rho and beta
  double acc_offset_std = 1e-6;    ///< white-acceleration std per trial^2, offset [m]
  double rate0_std = 0.01;         ///< initial rate std per trial, rho and beta
  double rate0_offset_std = 1e-4;  ///< initial rate std per trial, offset [m]
  // auto
  double forgetting = 0.9;   ///< weight of the past in the scores
  double switch_on = 0.8;    ///< a more extrapolating candidate below this fraction of the current
  double switch_off = 0.95;  ///< a less extrapolating one below 1 / switch_off of the current
  int min_evidence = 3;      ///< scored trials before auto may leave hold
  // the model guard (model_guard.hpp)
  double guard_radius = 0.9999;    ///< largest pole magnitude a planned model may have
  double guard_separation = 0.02;  ///< smallest distance of a zero from a pole
  ModelGuardConfig guard() const { return {guard_radius, guard_separation}; }
};

/// What the parameter filter ended trial i with.
struct TrialEstimate {
  ArxModel model;
  Eigen::MatrixXd covariance;  ///< of theta = [a, b, gamma]
};

/// The mean square of e(k), k = 0..n-1, over the samples whose y(k + 1) is valid in `valid` and in
/// `also_valid` (nullptr: all valid); NaN when none is. count: how many were.
double valid_mean_square(const Eigen::VectorXd& e, const std::uint8_t* valid,
                         const std::uint8_t* also_valid = nullptr, int* count = nullptr);

/// The trial the estimate came from, for auto's output score (where it has no tracking score).
struct TrialSignals {
  const Eigen::VectorXd& applied;       ///< u(0..N-1), what the plant received
  const Eigen::VectorXd& measured;      ///< y(0..N)
  double x0 = 0.0;                      ///< the homed position
  const std::uint8_t* valid = nullptr;  ///< y(k) valid where nonzero; nullptr: all
};

class Predictor {
 public:
  static constexpr int kCandidates = 5;  ///< hold, offset, gain + offset, all, response
  static constexpr int kQuantities = 3;  ///< rho, beta, o

  Predictor(PredictorKind kind, const ArxModel& nominal, const PredictorConfig& config = {});

  /// Takes the estimate of the trial just finished and, for auto's score, the mean square
  /// tracking error each candidate's plan gave it (`tracking`), or else that trial's input and
  /// output (`signals`); without either auto keeps its choice.
  void observe(const TrialEstimate& estimate, const TrialSignals* signals = nullptr,
               const std::array<double, kCandidates>* tracking = nullptr);
  /// theta^_{i+1|i}, guarded. Before any observation: the nominal model.
  ArxModel predict() const { return prediction_; }
  /// The prediction as the law uses it: the model, and for the response trend its extrapolation.
  Forecast forecast() const { return forecast_of(choice_); }
  /// Candidate c's prediction (0 hold, 1 offset, 2 gain and offset, 3 all, 4 response).
  Forecast candidate_forecast(int c) const { return forecast_of(c); }
  /// The latest estimate (hold's prediction), or the nominal model before any.
  const ArxModel& current() const { return current_; }

  PredictorKind kind() const { return kind_; }
  /// The candidate in use: 0 hold, 1 offset, 2 gain and offset, 3 all, 4 response.
  int choice() const { return choice_; }
  /// Short label: "hold", "trend", or for auto "auto(hold)", "auto(trend:o)",
  /// "auto(trend:gain,o)", "auto(trend:pole,gain,o)", "auto(trend:response)".
  std::string describe() const;
  /// auto's scores per candidate: the RMS of what it was scored on [m], the tracking error its
  /// plans gave (or the one-trial-ahead output prediction error); NaN before the first score.
  std::array<double, kCandidates> scores() const;
  int scored() const { return scored_; }
  /// The trend filters' rate estimates per trial: [rho, beta, o].
  std::vector<double> rates() const;
  /// Times the model guard replaced a prediction, and why the latest one was (empty: never).
  int guarded() const { return guarded_; }
  const std::string& guard_reason() const { return guard_reason_; }
  int observations() const { return observations_; }

  /// Everything the predictor has learned, as numbers (for persistence); import_state throws
  /// std::invalid_argument when the size does not fit this predictor's orders.
  std::vector<double> export_state() const;
  void import_state(const std::vector<double>& state);

 private:
  Eigen::Vector3d quantities(const ArxModel& m) const;
  Eigen::Vector3d variances(const TrialEstimate& e) const;
  ArxModel candidate_model(int candidate) const;
  Forecast forecast_of(int candidate) const;
  void score(const TrialSignals& s);
  void add_scores(const std::array<double, kCandidates>& mse);
  void remember(const TrialSignals* s);
  void update_trend(const Eigen::Vector3d& z, const Eigen::Vector3d& var);
  void decide();
  void update_prediction();

  PredictorKind kind_;
  ArxModel nominal_;
  PredictorConfig cfg_;
  Eigen::Vector3d scale_;
  ArxModel current_;
  ArxModel previous_;  ///< the estimate before current_ (the response trend's base)
  ArxModel prediction_;
  // trend: per quantity, state [p, rate] and its 2 x 2 covariance
  std::array<Eigen::Vector2d, kQuantities> x_{};
  std::array<Eigen::Matrix2d, kQuantities> P_{};
  std::array<ArxModel, kCandidates> candidates_{};  ///< each candidate's (guarded) prediction
  std::array<double, kCandidates> j_{};
  int choice_ = 0;
  double weight_sum_ = 0.0;
  int scored_ = 0;
  int observations_ = 0;
  int guarded_ = 0;
  std::string guard_reason_;
  // the last trial's signals, for the next score
  Eigen::VectorXd prev_u_, prev_y_;
  std::vector<std::uint8_t> prev_valid_;
};

}  // namespace akfilc

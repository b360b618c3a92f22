#pragma once
// Convergence diagnostics (spec section 7, Theorem 2).
//
// Contraction factor ||I - G^_{i+1} L_e||_2 with L_e = (R + G^T Q G)^-1 G^T Q. For scalar weights
// the singular values of I - G L_e are rho / (rho + q sigma^2) over the singular values sigma of
// G, so the factor is rho / (rho + q sigma_min(G)^2) < 1: always below one, whatever the real
// plant does (the spec measured 0.89 X, 0.80 Y). It is reported, not relied on.
// sigma_min comes from a Krylov (Lanczos) iteration on (G^T G)^-1, each step two O(N) triangular
// solves.
//
// Divergence guard: a genuinely diverging run (model gain of the wrong sign, or several times too
// small) multiplies its error every trial without bound; noise, drift and a predictor that
// extrapolates noise make the error wander near the noise floor, by up to 5x between trials
// (measured: akf-trend on `repetitive`), but never far above it. The spec's warning applies: a
// rule on growth alone ("three growing trials") fired on noise. So the guard fires when
//   (a) the error is worse than doing nothing: ||e_i|| > worse_than_idle ||r - d0||, with
//       ||r - d0|| the error of a trial with u = 0 (the nominal free response); or
//   (b) it grew by `streak` over consecutive growing trials and stands `significance` times
//       above the median of the last 10 trials that did not grow (a divergence that starts from
//       a converged run; the median, not the best trial, because one lucky trial made the rule
//       fire on noise when samples went missing).

#include <string>
#include <vector>

#include <Eigen/Core>

#include <akfilc/learning/solver.hpp>
#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

/// Smallest singular value of the N x N lifted G of the model (NaN if the iteration breaks down,
/// e.g. for a non-minimum-phase model whose inverse overflows).
double smallest_singular_value(const ArxModel& model, int samples, int iterations = 30);

/// rho / (rho + q sigma_min^2); 1 when sigma_min cannot be computed.
double contraction_factor(const ArxModel& model, const Weights& weights, int samples,
                          int iterations = 30);

struct ErrorStats {
  double mae = 0.0;      ///< mean |e|
  double rms = 0.0;      ///< sqrt(mean e^2)
  double max_abs = 0.0;  ///< max |e|
  double norm = 0.0;     ///< ||e||_2
};
ErrorStats error_stats(const Eigen::VectorXd& e);

struct DivergenceConfig {
  bool enabled = true;
  double worse_than_idle = 1.5;  ///< rule (a)
  double streak = 8.0;           ///< rule (b): growth over consecutive growing trials ...
  /// ... and ||e_i|| / median of the last 10 trials. 100: trials that could not be learned from
  /// (lost feedback) let the drift grow the error 10-30x, which is not divergence.
  double significance = 100.0;
};

class DivergenceGuard {
 public:
  explicit DivergenceGuard(DivergenceConfig config = {}) : cfg_(config) {}
  /// ||r - d0||, the error norm of a trial with u = 0 (rule (a)); 0 disables rule (a).
  void set_idle_error(double norm) { idle_ = norm; }
  /// Feeds trial i's error norm; returns true when the run is diverging (and stays tripped).
  bool observe(double error_norm);
  bool tripped() const { return tripped_; }
  const std::string& reason() const { return reason_; }
  /// ||e_i|| < ||e_{i-1}|| for the latest trial (true for the first one).
  bool monotonic() const { return monotonic_; }
  /// previous, minimum, streak, monotonic, tripped, then the recent norms (the idle error comes
  /// from the config).
  std::vector<double> export_state() const {
    std::vector<double> s{previous_, minimum_, streak_, monotonic_ ? 1.0 : 0.0,
                          tripped_ ? 1.0 : 0.0};
    s.insert(s.end(), recent_.begin(), recent_.end());
    return s;
  }
  void import_state(const std::vector<double>& s);

 private:
  DivergenceConfig cfg_;
  double idle_ = 0.0;
  double previous_ = -1.0;
  double minimum_ = -1.0;
  double streak_ = 1.0;
  std::vector<double> recent_;  // the last 10 norms, oldest first
  bool monotonic_ = true;
  bool tripped_ = false;
  std::string reason_;
};

}  // namespace akfilc

#pragma once
// Convergence diagnostics (spec section 7, Theorem 2).
//
// Contraction factor ||I - G^_{i+1} L_e||_2 with L_e = (R + G^T Q G)^-1 G^T Q. For scalar weights
// the singular values of I - G L_e are rho / (rho + q sigma^2) over the singular values sigma of
// G, so the factor is rho / (rho + q sigma_min(G)^2) < 1: always below one, whatever the real
// plant does (the spec measured 0.89 X, 0.80 Y). It is reported, not relied on.
// sigma_min comes from inverse power iteration on G^T G, each step two O(N) triangular solves.
//
// Divergence guard: a genuinely diverging run (model gain of the wrong sign, or several times too
// small) grows its error by a large factor every trial; noise and drift do not. The guard fires
// when one trial's error norm is `jump` times the previous one, or when it grew by `growth` on
// `consecutive` trials in a row. The spec's warning applies: a looser rule ("three growing
// trials") fired on noise; this one is tested on the paper and repetitive scenarios.

#include <string>

#include <Eigen/Core>

#include <akfilc/learning/solver.hpp>
#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

/// Smallest singular value of the N x N lifted G of the model (NaN if the iteration breaks down,
/// e.g. for a non-minimum-phase model whose inverse overflows).
double smallest_singular_value(const ArxModel& model, int samples, int iterations = 40);

/// rho / (rho + q sigma_min^2); 1 when sigma_min cannot be computed.
double contraction_factor(const ArxModel& model, const Weights& weights, int samples,
                          int iterations = 40);

struct ErrorStats {
  double mae = 0.0;      ///< mean |e|
  double rms = 0.0;      ///< sqrt(mean e^2)
  double max_abs = 0.0;  ///< max |e|
  double norm = 0.0;     ///< ||e||_2
};
ErrorStats error_stats(const Eigen::VectorXd& e);

struct DivergenceConfig {
  bool enabled = true;
  double jump = 4.0;    ///< fire when ||e_i|| > jump ||e_{i-1}||
  double growth = 1.5;  ///< ... or when it grew by this factor
  int consecutive = 2;  ///< ... on this many trials in a row
};

class DivergenceGuard {
 public:
  explicit DivergenceGuard(DivergenceConfig config = {}) : cfg_(config) {}
  /// Feeds trial i's error norm; returns true when the run is diverging (and stays tripped).
  bool observe(double error_norm);
  bool tripped() const { return tripped_; }
  const std::string& reason() const { return reason_; }
  /// ||e_i|| < ||e_{i-1}|| for the latest trial (true for the first one).
  bool monotonic() const { return monotonic_; }

 private:
  DivergenceConfig cfg_;
  double previous_ = -1.0;
  int growing_ = 0;
  bool monotonic_ = true;
  bool tripped_ = false;
  std::string reason_;
};

}  // namespace akfilc

#pragma once
// State filter on the ARX model (spec 5b): the filtered output y^(k) = x^(k|k) + o^.
//
// With the parameter filter's current a^, b^ and o^ = gamma^ / (1 - sum a^), the model in
// observer canonical form (n = max(na, nb), x_1 = y - o):
//     x(k+1) = A x(k) + B u(k) + e_1 w(k),   y(k) = x_1(k) + o + v(k)
//     A = [a_1 1 0 ..; a_2 0 1 ..; ..; a_n 0 .. 0],  B = [b_1 .. b_n]^T
// Kalman filter (predict, innovation, Joseph update) and covariance matching with floors:
//     Rx <- beta Rx + (1 - beta) max(nu^2 - P-_11, Rx_min)
//     Qx <- alpha Qx + (1 - alpha) max((K nu)_1^2, Qx_min)
// The spec records that the paper's literal rule (posterior residuals) collapses Rx so that the
// filter stops filtering; matching on the innovation with floors keeps a useful gain. Fixed
// sizes (3 x 3, unused states stay zero), no allocation.

#include <Eigen/Core>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

struct StateFilterConfig {
  double alpha = 0.98;
  double beta = 0.98;
  double qx0 = 4e-12;     ///< initial process noise variance [m^2] (2 um std)
  double rx0 = 25e-12;    ///< initial measurement noise variance [m^2] (5 um std)
  double qx_min = 1e-13;  ///< floor [m^2]
  double rx_min = 1e-12;  ///< floor [m^2]
  double p0 = 1e-10;      ///< initial state variance [m^2]
};

class StateFilter {
 public:
  using Vec = Eigen::Matrix<double, (kMaxNa > kMaxNb ? kMaxNa : kMaxNb), 1>;
  using Mat = Eigen::Matrix<double, Vec::RowsAtCompileTime, Vec::RowsAtCompileTime>;

  explicit StateFilter(const StateFilterConfig& config = {}) : cfg_(config) {}

  /// Start of a trial from the homed position x0 with the model of the trial.
  void begin_trial(const ArxModel& model, double x0);
  /// Takes the parameter filter's latest estimate (it changes every sample).
  void set_model(const ArxModel& model);
  /// u(k) applied, y(k+1) measured (or not: valid = false). Returns y^(k+1).
  double step(double u_k, double y_k1, bool valid = true);

  double output() const { return x_(0) + offset_; }
  double qx() const { return qx_; }
  double rx() const { return rx_; }
  /// The adapted covariances carry over from trial to trial (and across restarts).
  void set_covariances(double qx, double rx) {
    qx_ = qx;
    rx_ = rx;
  }
  double gain() const { return gain_; }

 private:
  StateFilterConfig cfg_;
  Mat A_ = Mat::Zero();
  Vec B_ = Vec::Zero();
  double offset_ = 0.0;
  int n_ = 1;
  Vec x_ = Vec::Zero();
  Mat P_ = Mat::Zero();
  double qx_ = 0.0;
  double rx_ = 0.0;
  double gain_ = 0.0;
};

}  // namespace akfilc

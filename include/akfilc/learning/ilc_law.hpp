#pragma once
// The learning law (spec section 6; the paper's eq. (18)-(21) corrected):
//
//     u_{i+1} = argmin_u ||r - G^_{i+1} u - d^_{i+1}||_Q^2 + ||u - u_i||_R^2
//
// solved in Theorem 1's incremental form, which uses the measured error e_i = r - y_i and so keeps
// ILC's robustness to what the model misses:
//
//     u_{i+1} = L_u u_i + L_e (e_i - (d^_{i+1} - d^_i)),
//     M = R + G^_{i+1}^T Q G^_{i+1},  L_u = M^-1 (R + G^_{i+1}^T Q G^_i),  L_e = M^-1 G^_{i+1}^T Q
//
// (the paper prints G_i^T Q G_i in L_u; the derivation (22)-(28) gives G_{i+1}^T Q G_i). With
// du = u - u_i this is exactly
//
//     du = argmin ||e~ - G^_{i+1} du||_Q^2 + ||du||_R^2,
//     e~ = e_i - (d^_{i+1} - d^_i) + (G^_i - G^_{i+1}) u_i
//        = e_i + (G^_i u_i + d^_i) - (G^_{i+1} u_i + d^_{i+1})      (two O(N) simulations)
//
// `current` is the model of the trial just run (G^_i, d^_i), `next` the predicted model of the
// next trial; with a Forecast (forecast.hpp) G^_{i+1} u_i + d^_{i+1} is its predicted response
// and the solve uses its model. With current == next it is norm-optimal ILC with that model. The
// paper's auxiliary term K2 (X^_i - X_i) is left out: the spec sets K2 = 0 (a scalar K2 has no
// consistent units).

#include <memory>

#include <Eigen/Core>

#include <akfilc/learning/solver.hpp>
#include <akfilc/lifted/arx_model.hpp>
#include <akfilc/lifted/forecast.hpp>

namespace akfilc {

class IlcLaw {
 public:
  IlcLaw(Weights weights, SolverKind solver);

  /// u_{i+1} from u_i and e_i = r - y_i (size N each); x0 is the homed position.
  const Eigen::VectorXd& update(const ArxModel& current, const ArxModel& next, double x0,
                                const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i);
  const Eigen::VectorXd& update(const ArxModel& current, const Forecast& next, double x0,
                                const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i);

  /// e~ of the latest update (for diagnostics and tests).
  const Eigen::VectorXd& corrected_error() const { return e_tilde_; }
  const Eigen::VectorXd& input() const { return u_next_; }
  const Weights& weights() const { return weights_; }
  SolverKind solver_kind() const { return kind_; }

 private:
  Weights weights_;
  SolverKind kind_;
  std::unique_ptr<Solver> solver_;
  Eigen::VectorXd e_tilde_;
  Eigen::VectorXd du_;
  Eigen::VectorXd u_next_;
};

}  // namespace akfilc

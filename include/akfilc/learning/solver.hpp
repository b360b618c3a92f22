#pragma once
// The minimiser at the heart of the learning law (spec section 6):
//
//     du = argmin ||e~ - G du||_Q^2 + ||du||_R^2,   Q = q I, R = rho I
//        = (R + G^T Q G)^-1 G^T Q e~
//
// for the lifted matrix G of an ARX model. Two solvers give the same du:
//   DenseSolver    forms M = R + G^T Q G and factors it (Eigen::LLT): O(N^3), the reference.
//   RiccatiSolver  the same problem as finite-horizon LQ tracking on the model's state-space form
//                  (backward Riccati recursion + forward pass, Amann, Owens & Rogers 1996): O(N).

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

enum class SolverKind { riccati, dense };
SolverKind parse_solver(const std::string& name);  ///< "riccati" | "dense"
std::string to_string(SolverKind kind);

struct Weights {
  double q = 1000.0;  ///< tracking weight, Q = q I
  double rho = 1e-3;  ///< input-change weight, R = rho I
  /// > 0: the learner sets rho per axis from this on its nominal model (learning_bandwidth.hpp);
  /// the solver uses q and rho only.
  double bandwidth_hz = 0.0;
};

class Solver {
 public:
  virtual ~Solver() = default;
  /// du (resized to e_tilde's size) for the model's G.
  virtual void solve(const ArxModel& model, const Weights& w, const Eigen::VectorXd& e_tilde,
                     Eigen::VectorXd& du) = 0;
};

class DenseSolver final : public Solver {
 public:
  void solve(const ArxModel& model, const Weights& w, const Eigen::VectorXd& e_tilde,
             Eigen::VectorXd& du) override;
};

/// Spec section 6, for x(t+1) = A x + B du, y = C x, x(0) = 0, error e~(t), t = 1..N:
///   backward  K(N) = C^T Q C,  M(t) = (R + B^T K(t+1) B)^-1,  F(t) = M(t) B^T K(t+1) A
///             K(t) = C^T Q C + A^T K(t+1) (A - B F(t))
///             xi(N) = C^T Q e~(N),  xi(t) = (A - B F(t))^T xi(t+1) + C^T Q e~(t)
///   forward   du(t) = -F(t) x(t) + M(t) B^T xi(t+1),  x(t+1) = A x(t) + B du(t)
/// with (A, B, C) the observer canonical form of the ARX model (n = max(na, nb)); the input is
/// scalar, so M(t) is a scalar and nothing is inverted. The workspace grows to the largest N seen
/// and is reused, so repeated solves of one size do not allocate.
class RiccatiSolver final : public Solver {
 public:
  void solve(const ArxModel& model, const Weights& w, const Eigen::VectorXd& e_tilde,
             Eigen::VectorXd& du) override;

 private:
  std::vector<double> work_;
};

std::unique_ptr<Solver> make_solver(SolverKind kind);

}  // namespace akfilc

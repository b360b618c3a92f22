#include <stdexcept>

#include <Eigen/Cholesky>

#include <akfilc/learning/solver.hpp>

namespace akfilc {

SolverKind parse_solver(const std::string& name) {
  if (name == "riccati") return SolverKind::riccati;
  if (name == "dense") return SolverKind::dense;
  throw std::invalid_argument("unknown solver '" + name + "' (expected riccati or dense)");
}

std::string to_string(SolverKind kind) {
  return kind == SolverKind::dense ? "dense" : "riccati";
}

void DenseSolver::solve(const ArxModel& model, const Weights& w, const Eigen::VectorXd& e_tilde,
                        Eigen::VectorXd& du) {
  const auto n = static_cast<int>(e_tilde.size());
  const Eigen::MatrixXd G = lifted_matrix(model, n);
  // M = rho I + q G^T G, formed as a symmetric rank update (half the flops of a full product).
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n) * w.rho;
  M.selfadjointView<Eigen::Lower>().rankUpdate(G.transpose(), w.q);
  const Eigen::LLT<Eigen::MatrixXd> llt(M.selfadjointView<Eigen::Lower>());
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("dense solve: M is not positive definite");
  du = llt.solve(w.q * (G.transpose() * e_tilde));
}

std::unique_ptr<Solver> make_solver(SolverKind kind) {
  if (kind == SolverKind::dense) return std::make_unique<DenseSolver>();
  return std::make_unique<RiccatiSolver>();
}

}  // namespace akfilc

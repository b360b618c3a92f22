#include <akfilc/learning/ilc_law.hpp>

namespace akfilc {

IlcLaw::IlcLaw(Weights weights, SolverKind solver)
    : weights_(weights), kind_(solver), solver_(make_solver(solver)) {}

const Eigen::VectorXd& IlcLaw::update(const ArxModel& current, const ArxModel& next, double x0,
                                      const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i) {
  e_tilde_ = e_i;
  if (!(current.na == next.na && current.nb == next.nb && current.a == next.a &&
        current.b == next.b && current.gamma == next.gamma)) {
    e_tilde_ += simulate(current, x0, u_i) - simulate(next, x0, u_i);
  }
  solver_->solve(next, weights_, e_tilde_, du_);
  u_next_ = u_i + du_;
  return u_next_;
}

}  // namespace akfilc

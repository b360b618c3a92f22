#include <akfilc/learning/ilc_law.hpp>

namespace akfilc {

IlcLaw::IlcLaw(Weights weights, SolverKind solver)
    : weights_(weights), kind_(solver), solver_(make_solver(solver)) {}

const Eigen::VectorXd& IlcLaw::update(const ArxModel& current, const ArxModel& next, double x0,
                                      const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i) {
  return update(current, Forecast{next, next, 0.0}, x0, u_i, e_i);
}

const Eigen::VectorXd& IlcLaw::update(const ArxModel& current, const Forecast& next, double x0,
                                      const Eigen::VectorXd& u_i, const Eigen::VectorXd& e_i) {
  e_tilde_ = e_i;
  const ArxModel& m = next.model;
  if (next.extrapolation != 0.0 || !(current.na == m.na && current.nb == m.nb && current.a == m.a &&
                                     current.b == m.b && current.gamma == m.gamma)) {
    e_tilde_ += simulate(current, x0, u_i) - forecast_response(next, x0, u_i);
  }
  solver_->solve(m, weights_, e_tilde_, du_);
  u_next_ = u_i + du_;
  return u_next_;
}

}  // namespace akfilc

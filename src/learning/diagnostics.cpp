#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include <akfilc/learning/diagnostics.hpp>

namespace akfilc {

double smallest_singular_value(const ArxModel& model, int samples, int iterations) {
  // Largest eigenvalue of A = (G^T G)^-1 = G^-1 G^-T, by Rayleigh-Ritz on the Krylov space of A
  // (Lanczos with full re-orthogonalisation): each step is two O(N) triangular solves, and it
  // converges far faster than plain power iteration on the clustered spectrum of a Toeplitz G.
  const int k = std::max(1, std::min(iterations, samples));
  Eigen::MatrixXd V(samples, k);
  Eigen::MatrixXd W(samples, k);
  V.col(0) = Eigen::VectorXd::Ones(samples).normalized();
  int used = 0;
  for (int j = 0; j < k; ++j) {
    const Eigen::VectorXd w = solve_lifted(model, solve_lifted_transpose(model, V.col(j)));
    if (!w.allFinite()) return std::numeric_limits<double>::quiet_NaN();
    W.col(j) = w;
    used = j + 1;
    if (j + 1 == k) break;
    Eigen::VectorXd next = w;
    for (int pass = 0; pass < 2; ++pass) {
      next -= V.leftCols(j + 1) * (V.leftCols(j + 1).transpose() * next);
    }
    const double n = next.norm();
    if (!(n > 1e-12 * w.norm())) break;  // the Krylov space is exhausted: H is exact
    V.col(j + 1) = next / n;
  }
  Eigen::MatrixXd H = V.leftCols(used).transpose() * W.leftCols(used);
  H = 0.5 * (H + H.transpose());
  const double lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues().maxCoeff();
  return lambda > 0.0 ? 1.0 / std::sqrt(lambda) : std::numeric_limits<double>::quiet_NaN();
}

double contraction_factor(const ArxModel& model, const Weights& w, int samples, int iterations) {
  const double s = smallest_singular_value(model, samples, iterations);
  if (!std::isfinite(s)) return 1.0;
  return w.rho / (w.rho + w.q * s * s);
}

ErrorStats error_stats(const Eigen::VectorXd& e) {
  ErrorStats s;
  if (e.size() == 0) return s;
  s.mae = e.cwiseAbs().mean();
  s.norm = e.norm();
  s.rms = s.norm / std::sqrt(static_cast<double>(e.size()));
  s.max_abs = e.cwiseAbs().maxCoeff();
  return s;
}

void DivergenceGuard::import_state(const std::vector<double>& s) {
  if (s.size() < 5 || s.size() > 15)
    throw std::invalid_argument("divergence guard state must have 5..15 values");
  recent_.assign(s.begin() + 5, s.end());
  previous_ = s[0];
  minimum_ = s[1];
  streak_ = s[2];
  monotonic_ = s[3] != 0.0;
  tripped_ = s[4] != 0.0;
  reason_ = tripped_ ? "diverged before the restart" : "";
}

bool DivergenceGuard::observe(double norm) {
  if (!std::isfinite(norm)) {
    monotonic_ = false;
    if (cfg_.enabled && !tripped_) {
      tripped_ = true;
      reason_ = "tracking error is not finite";
    }
    return tripped_;
  }
  if (previous_ >= 0.0) {
    monotonic_ = norm < previous_;
    streak_ = norm > previous_ ? streak_ * (previous_ > 0.0 ? norm / previous_ : 1e300) : 1.0;
  }
  minimum_ = minimum_ < 0.0 ? norm : std::min(minimum_, norm);
  double median = norm;
  if (!recent_.empty()) {
    std::vector<double> sorted = recent_;
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    median = sorted[sorted.size() / 2];
  }
  if (cfg_.enabled && !tripped_) {
    std::ostringstream why;
    if (idle_ > 0.0 && norm > cfg_.worse_than_idle * idle_) {
      why << "tracking error " << norm / idle_ << "x that of a trial with no input (limit "
          << cfg_.worse_than_idle << "x)";
      tripped_ = true;
    } else if (streak_ >= cfg_.streak && !recent_.empty() && norm >= cfg_.significance * median) {
      why << "tracking error grew " << streak_ << "x over consecutive trials, to " << norm / median
          << "x the median of the last " << recent_.size() << " trials";
      tripped_ = true;
    }
    if (tripped_) reason_ = why.str();
  }
  previous_ = norm;
  // The baseline holds trials that did not grow: a growth streak must not raise its own yardstick.
  if (streak_ == 1.0) {
    recent_.push_back(norm);
    if (recent_.size() > 10) recent_.erase(recent_.begin());
  }
  return tripped_;
}

}  // namespace akfilc

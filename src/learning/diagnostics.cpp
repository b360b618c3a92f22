#include <akfilc/learning/diagnostics.hpp>

#include <cmath>
#include <limits>
#include <sstream>

namespace akfilc {

double smallest_singular_value(const ArxModel& model, int samples, int iterations) {
  // Largest eigenvalue of (G^T G)^-1 = G^-1 G^-T by power iteration; its Rayleigh quotient
  // converges quickly in value even when the top of the spectrum is clustered (Toeplitz G).
  Eigen::VectorXd v = Eigen::VectorXd::Ones(samples).normalized();
  double lambda = std::numeric_limits<double>::quiet_NaN();
  for (int it = 0; it < iterations; ++it) {
    const Eigen::VectorXd w = solve_lifted(model, solve_lifted_transpose(model, v));
    const double n = w.norm();
    if (!std::isfinite(n) || n == 0.0) return std::numeric_limits<double>::quiet_NaN();
    lambda = v.dot(w);
    v = w / n;
  }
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

bool DivergenceGuard::observe(double norm) {
  if (previous_ >= 0.0) {
    monotonic_ = norm < previous_;
    const double ratio = previous_ > 0.0 ? norm / previous_ : std::numeric_limits<double>::infinity();
    growing_ = ratio > cfg_.growth ? growing_ + 1 : 0;
    if (cfg_.enabled && !tripped_) {
      std::ostringstream why;
      if (ratio > cfg_.jump) {
        why << "tracking error grew " << ratio << "x in one trial (limit " << cfg_.jump << "x)";
        tripped_ = true;
      } else if (growing_ >= cfg_.consecutive) {
        why << "tracking error grew more than " << cfg_.growth << "x on " << growing_
            << " trials in a row";
        tripped_ = true;
      }
      if (tripped_) reason_ = why.str();
    }
  }
  if (!std::isfinite(norm) && cfg_.enabled && !tripped_) {
    tripped_ = true;
    reason_ = "tracking error is not finite";
  }
  previous_ = norm;
  return tripped_;
}

}  // namespace akfilc

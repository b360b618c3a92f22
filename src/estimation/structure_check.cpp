#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/QR>

#include <akfilc/estimation/structure_check.hpp>

namespace akfilc {

namespace {

constexpr int kLags = 5;         // a one-sample delay or lag shows at lags 1-3
constexpr int kMinSamples = 50;  // fewer residuals: the autocorrelation is too noisy to judge

bool ok(const std::uint8_t* valid, Eigen::Index k) {
  return valid == nullptr || valid[k] != 0;
}

/// rho_l^MA of the measurement noise's moving average c = [1, -a_1, .., -a_na].
double noise_correlation(const Eigen::VectorXd& theta, int na, int l) {
  std::vector<double> c(static_cast<std::size_t>(na) + 1, 1.0);
  for (int j = 0; j < na; ++j) c[static_cast<std::size_t>(j) + 1] = -theta(j);
  double num = 0.0;
  double den = 0.0;
  for (std::size_t j = 0; j < c.size(); ++j) {
    den += c[j] * c[j];
    if (j + static_cast<std::size_t>(l) < c.size())
      num += c[j] * c[j + static_cast<std::size_t>(l)];
  }
  return num / den;
}

}  // namespace

StructureVerdict check_structure(const Eigen::VectorXd& y, const Eigen::VectorXd& u,
                                 const std::uint8_t* valid, int na, int nb, int start,
                                 double limit) {
  StructureVerdict v;
  const Eigen::Index N = u.size();
  const int np = na + nb + 1;
  if (y.size() != N + 1 || N == 0 || !(u.cwiseAbs().maxCoeff() > 0.0)) return v;
  // The rows whose regressor and target were all measured; row k predicts y(k+1).
  std::vector<Eigen::Index> rows;
  for (Eigen::Index k = std::max<Eigen::Index>({start, na - 1, nb - 1}); k < N; ++k) {
    bool all = ok(valid, k + 1);
    for (int j = 0; j < na && all; ++j) all = ok(valid, k - j);
    if (all) rows.push_back(k);
  }
  const auto n = static_cast<Eigen::Index>(rows.size());
  if (n < std::max(kMinSamples, 4 * np)) return v;
  Eigen::MatrixXd phi(n, np);
  Eigen::VectorXd target(n);
  for (Eigen::Index r = 0; r < n; ++r) {
    const Eigen::Index k = rows[static_cast<std::size_t>(r)];
    for (int j = 0; j < na; ++j) phi(r, j) = y(k - j);
    for (int j = 0; j < nb; ++j) phi(r, na + j) = u(k - j);
    phi(r, np - 1) = 1.0;
    target(r) = y(k + 1);
  }
  // Columns scaled to unit norm: y is in metres, u in drive units.
  const Eigen::VectorXd scale = phi.colwise().norm().cwiseMax(1e-300).transpose();
  const Eigen::MatrixXd scaled = phi * scale.cwiseInverse().asDiagonal();
  const Eigen::VectorXd theta =
      scale.cwiseInverse().asDiagonal() * scaled.colPivHouseholderQr().solve(target);
  Eigen::VectorXd e = target - phi * theta;
  e.array() -= e.mean();
  const double v0 = e.squaredNorm();
  if (!std::isfinite(v0)) return v;  // a value no sensor gives: judged on another trial
  v.checked = true;
  v.samples = static_cast<int>(n);
  // An exact fit (a noise-free plant of the model's structure) is adequate.
  if (!(v0 > 1e-24 * target.squaredNorm())) return v;
  v.excess = -1.0;
  for (int l = 1; l <= kLags; ++l) {
    double s = 0.0;
    for (Eigen::Index r = 0; r < n; ++r) {
      // Pairs of residuals l samples apart, both present.
      const Eigen::Index k = rows[static_cast<std::size_t>(r)];
      const auto it = std::lower_bound(rows.begin() + r, rows.end(), k + l);
      if (it != rows.end() && *it == k + l) s += e(r) * e(it - rows.begin());
    }
    const double excess = s / v0 - std::max(0.0, noise_correlation(theta, na, l));
    if (excess > v.excess) {
      v.excess = excess;
      v.lag = l;
    }
  }
  v.adequate = !(v.excess > limit);
  return v;
}

}  // namespace akfilc

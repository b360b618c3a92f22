#include <cmath>
#include <complex>
#include <stdexcept>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

ArxModel ArxModel::from_transfer_function(const TransferFunction& tf, double offset, int na,
                                          int nb) {
  if (na < 1 || na > kMaxNa || nb < 1 || nb > kMaxNb) {
    throw std::invalid_argument("ARX orders must be 1 <= na <= " + std::to_string(kMaxNa) +
                                " and 1 <= nb <= " + std::to_string(kMaxNb));
  }
  if (tf.order() > na || tf.order() > nb) {
    throw std::invalid_argument("ARX(" + std::to_string(na) + "," + std::to_string(nb) +
                                ") cannot represent a transfer function of order " +
                                std::to_string(tf.order()));
  }
  ArxModel m;
  m.na = na;
  m.nb = nb;
  for (int j = 0; j < tf.order(); ++j) {
    m.a[j] = tf.a()[j];
    m.b[j] = tf.b()[j];
  }
  m.set_offset(offset);
  return m;
}

ArxModel ArxModel::from_theta(int na, int nb, const double* theta) {
  ArxModel m;
  m.na = na;
  m.nb = nb;
  for (int j = 0; j < na; ++j) m.a[j] = theta[j];
  for (int j = 0; j < nb; ++j) m.b[j] = theta[na + j];
  m.gamma = theta[na + nb];
  return m;
}

void ArxModel::to_theta(double* theta) const {
  for (int j = 0; j < na; ++j) theta[j] = a[j];
  for (int j = 0; j < nb; ++j) theta[na + j] = b[j];
  theta[na + nb] = gamma;
}

double ArxModel::sum_a() const {
  double s = 0.0;
  for (int j = 0; j < na; ++j) s += a[j];
  return s;
}

double ArxModel::offset() const {
  const double den = 1.0 - sum_a();
  return std::abs(den) > 1e-9 ? gamma / den : 0.0;
}

bool ArxModel::is_stable() const {
  for (auto p : arx_poles(a.data(), na)) {
    if (!(std::abs(p) < 1.0)) return false;
  }
  return true;
}

namespace {

// The difference equation over one trial; y_hist holds y(k), y(k-1), ..., u_hist u(k-1), ....
Eigen::VectorXd run(const ArxModel& m, double y_init, double gamma, const Eigen::VectorXd& u,
                    Eigen::Index samples) {
  std::array<double, kMaxNa> yh{};
  std::array<double, kMaxNb> uh{};
  yh.fill(y_init);
  Eigen::VectorXd y(samples);
  for (Eigen::Index k = 0; k < samples; ++k) {
    for (int j = m.nb - 1; j > 0; --j) uh[j] = uh[j - 1];
    uh[0] = u.size() != 0 ? u(k) : 0.0;
    double next = gamma;
    for (int j = 0; j < m.na; ++j) next += m.a[j] * yh[j];
    for (int j = 0; j < m.nb; ++j) next += m.b[j] * uh[j];
    for (int j = m.na - 1; j > 0; --j) yh[j] = yh[j - 1];
    yh[0] = next;
    y(k) = next;
  }
  return y;
}

}  // namespace

Eigen::VectorXd impulse_response(const ArxModel& m, int samples) {
  Eigen::VectorXd u = Eigen::VectorXd::Zero(samples);
  if (samples > 0) u(0) = 1.0;
  return run(m, 0.0, 0.0, u, samples);
}

Eigen::MatrixXd lifted_matrix(const ArxModel& m, int samples) {
  const Eigen::VectorXd g = impulse_response(m, samples);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(samples, samples);
  for (int l = 0; l < samples; ++l) G.col(l).tail(samples - l) = g.head(samples - l);
  return G;
}

Eigen::VectorXd free_response(const ArxModel& m, double x0, int samples) {
  return run(m, x0 + m.offset(), m.gamma, Eigen::VectorXd(), samples);
}

Eigen::VectorXd simulate(const ArxModel& m, double x0, const Eigen::VectorXd& u) {
  return run(m, x0 + m.offset(), m.gamma, u, u.size());
}

Eigen::VectorXd apply_lifted(const ArxModel& m, const Eigen::VectorXd& u) {
  return run(m, 0.0, 0.0, u, u.size());
}

// G = Ta^-1 Tb, with Ta the banded Toeplitz matrix of [1, -a_1, .., -a_na] and Tb that of
// [b_1, .., b_nb] (both lower triangular, row k <-> y(k+1), column l <-> u(l)). So G x = y is
// Tb x = Ta y: one banded product and one banded forward substitution.
Eigen::VectorXd solve_lifted(const ArxModel& m, const Eigen::VectorXd& y) {
  const Eigen::Index n = y.size();
  Eigen::VectorXd w(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    double s = y(k);
    for (int j = 1; j <= m.na && k - j >= 0; ++j) s -= m.a[j - 1] * y(k - j);
    w(k) = s;
  }
  Eigen::VectorXd x(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    double s = w(k);
    for (int j = 2; j <= m.nb && k - j + 1 >= 0; ++j) s -= m.b[j - 1] * x(k - j + 1);
    x(k) = s / m.b[0];
  }
  return x;
}

// G^T = Tb^T Ta^-T: G^T x = y is Ta^T x = Tb^-T y, both upper triangular: backward passes.
Eigen::VectorXd solve_lifted_transpose(const ArxModel& m, const Eigen::VectorXd& y) {
  const Eigen::Index n = y.size();
  Eigen::VectorXd w(n);  // Tb^T w = y
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    double s = y(k);
    for (int j = 2; j <= m.nb && k + j - 1 < n; ++j) s -= m.b[j - 1] * w(k + j - 1);
    w(k) = s / m.b[0];
  }
  Eigen::VectorXd x(n);  // x = Ta^T w
  for (Eigen::Index k = 0; k < n; ++k) {
    double s = w(k);
    for (int j = 1; j <= m.na && k + j < n; ++j) s -= m.a[j - 1] * w(k + j);
    x(k) = s;
  }
  return x;
}

}  // namespace akfilc

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include <akfilc/plant/transfer_function.hpp>

namespace akfilc {

TransferFunction::TransferFunction(std::vector<double> numerator, std::vector<double> denominator) {
  // Leading zeros of the numerator would raise the relative degree; reject rather than guess.
  if (denominator.size() < 2) {
    throw std::invalid_argument("denominator must have degree >= 1");
  }
  if (denominator.front() == 0.0 || !std::isfinite(denominator.front())) {
    throw std::invalid_argument("leading denominator coefficient must be non-zero");
  }
  if (numerator.size() + 1 != denominator.size()) {
    throw std::invalid_argument(
        "numerator degree must be denominator degree - 1 (one-step relative degree)");
  }
  if (numerator.front() == 0.0) {
    throw std::invalid_argument("leading numerator coefficient must be non-zero");
  }
  for (double c : numerator) {
    if (!std::isfinite(c)) throw std::invalid_argument("numerator coefficients must be finite");
  }
  for (double c : denominator) {
    if (!std::isfinite(c)) throw std::invalid_argument("denominator coefficients must be finite");
  }
  const double lead = denominator.front();
  const std::size_t n = denominator.size() - 1;
  a_.resize(n);
  b_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    a_[j] = -denominator[j + 1] / lead;
    b_[j] = numerator[j] / lead;
  }
}

TransferFunction TransferFunction::first_order(double b, double a) {
  return TransferFunction({b}, {1.0, -a});
}

std::vector<std::complex<double>> arx_poles(const double* c, int n) {
  if (n == 1) return {std::complex<double>(c[0], 0.0)};
  // Companion matrix of z^n - c_1 z^(n-1) - ... - c_n.
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j) comp(0, j) = c[j];
  for (int j = 1; j < n; ++j) comp(j, j - 1) = 1.0;
  Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
  std::vector<std::complex<double>> out(n);
  for (int j = 0; j < n; ++j) out[j] = es.eigenvalues()(j);
  return out;
}

std::vector<std::complex<double>> TransferFunction::poles() const {
  return arx_poles(a_.data(), order());
}

double TransferFunction::spectral_radius() const {
  double r = 0.0;
  for (auto p : poles()) r = std::max(r, std::abs(p));
  return r;
}

double TransferFunction::dc_gain() const {
  const double sa = std::accumulate(a_.begin(), a_.end(), 0.0);
  const double sb = std::accumulate(b_.begin(), b_.end(), 0.0);
  return sb / (1.0 - sa);
}

}  // namespace akfilc

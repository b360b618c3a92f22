#include <complex>
#include <numbers>

#include <akfilc/learning/learning_bandwidth.hpp>

namespace akfilc {

double bandwidth_rho(const ArxModel& m, double q, double bandwidth_hz, double period) {
  // G(z) = z^-1 (b_1 + b_2 z^-1 + ..) / (1 - a_1 z^-1 - ..); the delay has magnitude 1.
  const std::complex<double> zinv =
      std::polar(1.0, -2.0 * std::numbers::pi * bandwidth_hz * period);
  std::complex<double> num = 0.0;
  std::complex<double> den = 1.0;
  std::complex<double> p = 1.0;
  for (int j = 0; j < m.nb; ++j, p *= zinv) num += m.b[static_cast<std::size_t>(j)] * p;
  p = zinv;
  for (int i = 0; i < m.na; ++i, p *= zinv) den -= m.a[static_cast<std::size_t>(i)] * p;
  return q * std::norm(num / den);
}

double equivalent_bandwidth(const ArxModel& m, double q, double rho, double period) {
  constexpr int kPoints = 1000;
  const double nyquist = 0.5 / period;
  for (int i = 1; i < kPoints; ++i) {
    const double f = nyquist * i / kPoints;
    if (bandwidth_rho(m, q, f, period) <= rho) return f;
  }
  return nyquist;
}

}  // namespace akfilc

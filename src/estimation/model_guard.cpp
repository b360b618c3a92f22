#include <cmath>
#include <complex>
#include <cstdio>
#include <vector>

#include <akfilc/estimation/model_guard.hpp>
#include <akfilc/plant/transfer_function.hpp>

namespace akfilc {

namespace {

/// Roots of b_1 z^(nb-1) + ... + b_nb (none for nb = 1 or b_1 = 0).
std::vector<std::complex<double>> zeros(const ArxModel& m) {
  if (m.nb < 2 || m.b[0] == 0.0) return {};
  double c[kMaxNb];
  for (int j = 1; j < m.nb; ++j) c[j - 1] = -m.b[j] / m.b[0];
  return arx_poles(c, m.nb - 1);
}

std::string text(std::complex<double> z) {
  char buf[64];
  if (std::abs(z.imag()) < 1e-12) {
    std::snprintf(buf, sizeof buf, "%.4g", z.real());
  } else {
    std::snprintf(buf, sizeof buf, "%.4g%+.4gj", z.real(), z.imag());
  }
  return buf;
}

double static_gain(const ArxModel& m) {
  double sb = 0.0;
  for (int j = 0; j < m.nb; ++j) sb += m.b[j];
  return sb / (1.0 - m.sum_a());
}

}  // namespace

double spectral_radius(const ArxModel& m) {
  double r = 0.0;
  for (auto p : arx_poles(m.a.data(), m.na)) r = std::max(r, std::abs(p));
  return r;
}

std::string model_problem(const ArxModel& m, const ArxModel& nominal,
                          const ModelGuardConfig& config) {
  const auto poles = arx_poles(m.a.data(), m.na);
  for (auto p : poles) {
    if (!(std::abs(p) < config.max_radius)) {
      return "pole " + text(p) + " outside |z| < " + std::to_string(config.max_radius);
    }
  }
  for (auto z : zeros(m)) {
    for (auto p : poles) {
      if (std::abs(z - p) < config.min_separation) {
        return "pole " + text(p) + " and zero " + text(z) + " nearly cancel";
      }
    }
  }
  const double g = static_gain(m);
  if (!(std::isfinite(g) && g != 0.0)) {
    return "static gain " + text(g) + " is zero or not finite (nominal " +
           text(static_gain(nominal)) + ")";
  }
  return {};
}

}  // namespace akfilc

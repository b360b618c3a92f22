#pragma once
// A discrete transfer function G(z) = num(z) / den(z), coefficients in descending powers of z.
//
// Spec section 2: every axis is a SISO channel with one-step relative degree, so the numerator
// has exactly one degree less than the denominator. In difference-equation (ARX) form, with the
// denominator normalised to be monic:
//
//     y(k) = a_1 y(k-1) + ... + a_n y(k-n) + b_1 u(k-1) + ... + b_n u(k-n)
//     den(z) = z^n - a_1 z^(n-1) - ... - a_n,   num(z) = b_1 z^(n-1) + ... + b_n
//
// e.g. the paper's X axis Gx(z) = 0.000691 / (z - 0.9324): num {0.000691}, den {1, -0.9324}.

#include <complex>
#include <string>
#include <vector>

namespace akfilc {

class TransferFunction {
 public:
  TransferFunction() = default;
  /// Throws std::invalid_argument with a reason when the function is not strictly proper with
  /// relative degree one, or the leading denominator coefficient is zero.
  TransferFunction(std::vector<double> numerator, std::vector<double> denominator);

  /// b / (z - a), the paper's first-order axis.
  static TransferFunction first_order(double b, double a);

  int order() const { return static_cast<int>(a_.size()); }
  /// ARX coefficients a_1..a_n and b_1..b_n (see the header comment).
  const std::vector<double>& a() const { return a_; }
  const std::vector<double>& b() const { return b_; }
  std::vector<std::complex<double>> poles() const;
  /// Largest pole magnitude; the function is stable when it is below one.
  double spectral_radius() const;
  bool is_stable() const { return spectral_radius() < 1.0; }
  /// G(1) = sum b / (1 - sum a).
  double dc_gain() const;

 private:
  std::vector<double> a_;
  std::vector<double> b_;
};

/// Roots of z^n - c_1 z^(n-1) - ... - c_n, i.e. of the ARX denominator with coefficients c.
std::vector<std::complex<double>> arx_poles(const double* c, int n);

}  // namespace akfilc

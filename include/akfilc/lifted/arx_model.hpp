#pragma once
// The controller's model of one axis, ARX(na, nb) with offset (spec sections 4 and 5a):
//
//     y(k+1) = a_1 y(k) + ... + a_na y(k-na+1) + b_1 u(k) + ... + b_nb u(k-nb+1) + gamma
//     gamma  = (1 - sum a) o                      (o: the sensor offset)
//
// and the lifted form of one trial built from it (spec section 4):
//
//     y = G u + d,   G[k-1][l] = g(k-l) (lower-triangular impulse response, g(1) = b_1),
//                    d = the free response from the homed state plus the offset,
//                        y(<=0) = x0 + o, u(<0) = 0; first order: d(k) = a^k x0 + o.
//
// theta = [a_1..a_na, b_1..b_nb, gamma] is the parameter filter's state (spec 5a).

#include <array>

#include <Eigen/Core>

#include <akfilc/plant/transfer_function.hpp>

namespace akfilc {

inline constexpr int kMaxNa = 3;
inline constexpr int kMaxNb = 3;
inline constexpr int kMaxParams = kMaxNa + kMaxNb + 1;

struct ArxModel {
  int na = 1;
  int nb = 1;
  std::array<double, kMaxNa> a{};
  std::array<double, kMaxNb> b{};
  double gamma = 0.0;

  /// The ARX form of a transfer function (orders padded with zero coefficients when the model
  /// is of higher order than the function). Throws std::invalid_argument when na, nb are out of
  /// range or below the function's order.
  static ArxModel from_transfer_function(const TransferFunction& tf, double offset, int na, int nb);
  /// From theta = [a.., b.., gamma] (size na + nb + 1).
  static ArxModel from_theta(int na, int nb, const double* theta);

  int parameter_count() const { return na + nb + 1; }
  void to_theta(double* theta) const;
  double sum_a() const;
  /// o = gamma / (1 - sum a); 0 when 1 - sum a is too close to zero to divide by.
  double offset() const;
  /// Sets gamma from an offset: gamma = (1 - sum a) o.
  void set_offset(double o) { gamma = (1.0 - sum_a()) * o; }
  /// All roots of z^na - a_1 z^(na-1) - ... strictly inside the unit circle.
  bool is_stable() const;
  /// The state dimension of the minimal (observer canonical) realisation: max(na, nb).
  int state_dimension() const { return na > nb ? na : nb; }
};

/// g(1..N): the impulse response, first column of G.
Eigen::VectorXd impulse_response(const ArxModel& m, int samples);
/// The dense N x N lifted matrix G (for the dense solver and tests; O(N^2) memory).
Eigen::MatrixXd lifted_matrix(const ArxModel& m, int samples);
/// d(1..N): free response from y(<=0) = x0 + o with u = 0.
Eigen::VectorXd free_response(const ArxModel& m, double x0, int samples);
/// y(1..N) = G u + d for u(0..N-1), by the difference equation (O(N)).
Eigen::VectorXd simulate(const ArxModel& m, double x0, const Eigen::VectorXd& u);
/// y = G u with zero initial state and no offset (O(N)).
Eigen::VectorXd apply_lifted(const ArxModel& m, const Eigen::VectorXd& u);
/// x with G x = y, by inverse filtering (O(N)). G is invertible because b_1 != 0.
Eigen::VectorXd solve_lifted(const ArxModel& m, const Eigen::VectorXd& y);
/// x with G^T x = y (O(N)).
Eigen::VectorXd solve_lifted_transpose(const ArxModel& m, const Eigen::VectorXd& y);

}  // namespace akfilc

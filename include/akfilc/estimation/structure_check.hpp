#pragma once
// Does one trial's data fit the ARX(na, nb) structure of the model? (docs/algorithm.md 9, "The
// structure check"). The within-trial correction inverts the model sample by sample, so a delay,
// a lag or a resonance the model lacks turns it against the plant; this test is asked before
// the correction runs, on an uncorrected (open-loop) trial (after an upgrade from a state
// without its verdict: on the next uncorrected one).
//
// Least squares of y(k+1) = phi(k)^T theta over the trial (phi as in parameter_filter.hpp), then
// the residuals' autocorrelation rho_l, l = 1..kLags. With the right structure the residual is
// w(k) + A(z) v(k+1) (equation noise w, measurement noise v), whose autocorrelation lies between
// 0 and that of the moving average c = [1, -a_1, .., -a_na] alone:
//
//     rho_l^MA = sum_j c_j c_(j+l) / sum_j c_j^2
//
// Unmodelled dynamics add a part driven by the smooth input: positive correlation over many
// lags. The test statistic is the largest excess max_l (rho_l - max(0, rho_l^MA)).
// O(N (na + nb)^2 + N log N), allocates: for the learning thread between trials.

#include <cstdint>

#include <Eigen/Core>

namespace akfilc {

struct StructureVerdict {
  bool checked = false;  ///< false: too few valid, excited, finite samples to judge
  bool adequate = true;
  double excess = 0.0;  ///< the largest rho_l - max(0, rho_l^MA)
  int lag = 0;          ///< where
  int samples = 0;      ///< residuals the autocorrelation was taken over
};

/// y(0..N), u(0..N-1) (the input the plant received); valid[k] == 0: y(k) lost (nullptr: all
/// valid). Judges y(k+1) for k >= start. Inadequate when the excess is above limit.
StructureVerdict check_structure(const Eigen::VectorXd& y, const Eigen::VectorXd& u,
                                 const std::uint8_t* valid, int na, int nb, int start,
                                 double limit);

}  // namespace akfilc

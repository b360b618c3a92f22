#include <algorithm>

#include <akfilc/estimation/state_filter.hpp>

namespace akfilc {

void StateFilter::set_model(const ArxModel& m) {
  n_ = m.state_dimension();
  A_.setZero();
  B_.setZero();
  for (int j = 0; j < n_; ++j) {
    A_(j, 0) = j < m.na ? m.a[j] : 0.0;
    if (j + 1 < n_) A_(j, j + 1) = 1.0;
    B_(j) = j < m.nb ? m.b[j] : 0.0;
  }
  offset_ = m.offset();
}

void StateFilter::begin_trial(const ArxModel& m, double x0) {
  set_model(m);
  // The state that reproduces the ARX convention y(<=0) = x0, u(<0) = 0:
  // x_1 = x0, x_j = x0 (a_j + .. + a_n) for j >= 2.
  x_.setZero();
  x_(0) = x0;
  for (int j = 1; j < n_; ++j) {
    double s = 0.0;
    for (int l = j; l < m.na; ++l) s += m.a[l];
    x_(j) = x0 * s;
  }
  P_.setZero();
  P_.topLeftCorner(n_, n_).diagonal().setConstant(cfg_.p0);
  if (qx_ == 0.0) {  // covariances carry over from trial to trial once adapted
    qx_ = cfg_.qx0;
    rx_ = cfg_.rx0;
  }
}

double StateFilter::step(double u_k, double y_k1, bool valid) {
  const Vec xm = A_ * x_ + B_ * u_k;
  Mat Pm = A_ * P_ * A_.transpose();
  Pm(0, 0) += qx_;
  if (!valid) {  // prediction only
    x_ = xm;
    P_ = Pm;
    return output();
  }
  const double nu = y_k1 - offset_ - xm(0);
  const double S = Pm(0, 0) + rx_;
  const Vec K = Pm.col(0) / S;
  x_ = xm + K * nu;
  Mat IKH = Mat::Identity();
  IKH.col(0) -= K;
  P_ = IKH * Pm * IKH.transpose() + (rx_ * K) * K.transpose();
  rx_ = cfg_.beta * rx_ + (1.0 - cfg_.beta) * std::max(nu * nu - Pm(0, 0), cfg_.rx_min);
  const double knu = K(0) * nu;
  qx_ = cfg_.alpha * qx_ + (1.0 - cfg_.alpha) * std::max(knu * knu, cfg_.qx_min);
  gain_ = K(0);
  return output();
}

}  // namespace akfilc

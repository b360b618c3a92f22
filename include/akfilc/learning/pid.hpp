#pragma once
// The PID baseline of the paper (spec section 6), the same every trial (it does not learn):
//     u(k) = Kp e(k) + Ki Ts sum_{l<=k} e(l) + Kd (e(k) - e(k-1)) / Ts

namespace akfilc {

struct PidGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
};

class Pid {
 public:
  Pid(PidGains gains, double ts) : g_(gains), ts_(ts) {}
  void reset() {
    integral_ = 0.0;
    previous_ = 0.0;
    first_ = true;
  }
  double update(double e) {
    integral_ += e * ts_;
    const double de = first_ ? 0.0 : (e - previous_) / ts_;
    first_ = false;
    previous_ = e;
    return g_.kp * e + g_.ki * integral_ + g_.kd * de;
  }

 private:
  PidGains g_;
  double ts_;
  double integral_ = 0.0;
  double previous_ = 0.0;
  bool first_ = true;
};

}  // namespace akfilc

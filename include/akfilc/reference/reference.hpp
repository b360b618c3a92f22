#pragma once
// The reference trajectory of a trial (spec section 3): r_j(k) for k = 0..N, one column per axis.
// Row 0 is where the trial starts (it should equal the homed position); rows 1..N are what the
// outputs y(1..N) must follow.
//
// The paper's profile, h = k Ts / T in [0, 1]:
//     r1(h) = 0.2 sin(2 pi h + pi),   r2(h) = 0.01 h + 0.02 sin(3 pi h + pi/2)

#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace akfilc {

class Reference {
 public:
  Reference() = default;
  /// samples: (N + 1) x axes.
  explicit Reference(Eigen::MatrixXd samples);

  int samples() const { return static_cast<int>(r_.rows()) - 1; }  ///< N
  int axes() const { return static_cast<int>(r_.cols()); }
  double start(int axis) const { return r_(0, axis); }
  /// r(1..N) of one axis, the vector the lifted error e = r - y is taken against.
  Eigen::VectorXd tracked(int axis) const { return r_.col(axis).tail(samples()); }
  const Eigen::MatrixXd& table() const { return r_; }

 private:
  Eigen::MatrixXd r_;
};

/// The paper's two-axis profile over N samples (T = N Ts; h = k / N).
Reference paper_reference(int samples);

/// Thrown for a reference file that cannot be used; what() names the file and line.
class ReferenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads a reference from CSV: rows k = 0..N, one numeric column per axis, comma separated.
/// An optional first line of column names and '#' comment lines are skipped.
Reference load_reference_csv(const std::string& path, int axes);

}  // namespace akfilc

#pragma once
// Per-sample adaptive Kalman filter on the ARX regression (spec 5a; the paper's eq. (13)-(16)).
//
//     theta  = [a_1..a_na, b_1..b_nb, gamma]^T,   phi(k) = [y(k)..y(k-na+1), u(k)..u(k-nb+1), 1]^T
//     y(k+1) = phi(k)^T theta(k) + eps(k),         theta(k+1) = theta(k) + omega(k)
//
// Each sample (eq. (13)-(15) with A = I, C = phi^T):
//     P-    = P + diag(Qth)
//     nu    = y(k+1) - phi^T theta,   S = phi^T P- phi + Reps,   K = P- phi / S
//     theta = theta + K nu
//     P     = (I - K phi^T) P- (I - K phi^T)^T + K Reps K^T          (Joseph form: stays PD)
// Adaptation (eq. (16), Sage-Husa covariance matching, 0 < alpha, beta < 1):
//     Reps <- beta Reps + (1 - beta) max(nu^2 - phi^T P- phi, Reps_min)
//     Qth  <- clip(alpha Qth + (1 - alpha) (K nu)^2, Qth_min, Qth_max)   (element-wise)
//
// Safeguards the spec measured as necessary (all here): Qth clipped tightly (per-sample std
// 1e-7..1e-6 of each parameter's scale), P inflated once at the start of each trial instead
// (P <- P_end + diag(Qtrial)), an excitation gate (no update while |u(k)| <= u_gate: trial 0 has
// u = 0 and would drag a towards zero), and the Joseph form. Samples marked invalid (lost or
// rejected feedback) are skipped, and so is every later sample whose regressor still holds one.
//
// Scales (spec 5a): |a_j,0| for a_j, |b_j,0| for b_j, (1 - sum a_0) x 1 mm for gamma.
//
// Fixed sizes: ArxParameterFilter<NP> works on Eigen fixed-size types, NP = na + nb + 1, so
// step() never allocates. ParameterFilter picks the instantiation for run-time orders.

#include <array>
#include <cmath>
#include <variant>

#include <Eigen/Core>

#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

struct ParameterFilterConfig {
  double alpha = 0.98;      ///< forgetting factor of the Qth rule
  double beta = 0.98;       ///< forgetting factor of the Reps rule
  double u_gate = 0.0;      ///< no update while |u(k)| <= u_gate
  double reps0 = 1e-10;     ///< initial Reps [m^2]
  double reps_min = 1e-14;  ///< floor of the Reps rule [m^2]
  // Standard deviations relative to each parameter's scale (see the header comment).
  double qth_std_init = 3e-7;      ///< initial per-sample std of omega
  double qth_std_min = 1e-7;       ///< lower clip of the per-sample std
  double qth_std_max = 1e-6;       ///< upper clip of the per-sample std
  double p0_std = 0.20;            ///< initial std of a, b (relative)
  double p0_offset_std = 1e-3;     ///< initial std of the offset [m]
  double trial_std = 0.03;         ///< P inflation at each trial start, a and b (relative)
  double trial_offset_std = 1e-4;  ///< P inflation at each trial start, offset [m]
};

/// Counters and the latest values of one filter, for monitoring.
struct ParameterFilterStats {
  long updates = 0;                  ///< samples that updated theta
  long gated = 0;                    ///< samples skipped by the excitation gate
  long invalid = 0;                  ///< samples skipped for missing or rejected feedback
  double innovation = 0.0;           ///< nu of the latest update [m]
  double innovation_variance = 0.0;  ///< its expected variance S = phi^T P- phi + Reps [m^2]
};

template <int NP>
class ArxParameterFilter {
  static_assert(NP >= 3 && NP <= kMaxParams, "NP = na + nb + 1");

 public:
  using Vec = Eigen::Matrix<double, NP, 1>;
  using Mat = Eigen::Matrix<double, NP, NP>;

  /// nominal: the model the filter starts from and whose coefficients set the scales.
  ArxParameterFilter(const ArxModel& nominal, const ParameterFilterConfig& config)
      : na_(nominal.na), nb_(nominal.nb), cfg_(config) {
    // Scales of spec 5a; a coefficient that is zero in the nominal model (an over-parametrised
    // order) borrows the largest scale of its group, so it may still move.
    double amax = 0.0;
    double bmax = 0.0;
    for (int j = 0; j < na_; ++j) amax = std::max(amax, std::abs(nominal.a[j]));
    for (int j = 0; j < nb_; ++j) bmax = std::max(bmax, std::abs(nominal.b[j]));
    for (int j = 0; j < na_; ++j) scale_(j) = nominal.a[j] != 0.0 ? std::abs(nominal.a[j]) : amax;
    for (int j = 0; j < nb_; ++j)
      scale_(na_ + j) = nominal.b[j] != 0.0 ? std::abs(nominal.b[j]) : bmax;
    const double one_minus_sum_a = std::max(std::abs(1.0 - nominal.sum_a()), 1e-6);
    scale_(NP - 1) = one_minus_sum_a * 1e-3;  // (1 - sum a) x 1 mm
    Vec p0_std = cfg_.p0_std * scale_;
    p0_std(NP - 1) = one_minus_sum_a * cfg_.p0_offset_std;
    trial_var_ = (cfg_.trial_std * scale_).array().square();
    trial_var_(NP - 1) = std::pow(one_minus_sum_a * cfg_.trial_offset_std, 2);
    qth_min_ = (cfg_.qth_std_min * scale_).array().square();
    qth_max_ = (cfg_.qth_std_max * scale_).array().square();
    Vec theta0;
    nominal.to_theta(theta0.data());
    reset(theta0, p0_std.array().square().matrix().asDiagonal());
  }

  /// Back to the start: theta0, P0, Reps0, Qth at its initial value.
  void reset(const Vec& theta0, const Mat& P0) {
    theta_ = theta0;
    P_ = P0;
    reps_ = cfg_.reps0;
    qth_ = (cfg_.qth_std_init * scale_).array().square();
    qth_ = qth_.cwiseMax(qth_min_).cwiseMin(qth_max_);
    stats_ = {};
  }

  /// Start of a trial: theta from the predictor, P <- P_end + diag(Qtrial), the regressor
  /// history from the homed sample y(0): y(<0) = y(0), u(<0) = 0.
  void begin_trial(const Vec& prior, double y0, bool y0_valid = true) {
    theta_ = prior;
    P_ += trial_var_.asDiagonal();
    yh_.fill(y0);
    yv_.fill(y0_valid);
    uh_.fill(0.0);
    stats_ = {};
  }

  /// One sample: u(k) was applied, y(k+1) was measured (valid = false: it was not).
  /// Returns true when theta was updated.
  bool step(double u_k, double y_k1, bool valid = true) {
    for (int j = nb_ - 1; j > 0; --j) uh_[j] = uh_[j - 1];
    uh_[0] = u_k;
    bool regressor_valid = valid;
    for (int j = 0; j < na_; ++j) regressor_valid = regressor_valid && yv_[j];
    bool updated = false;
    if (!regressor_valid) {
      ++stats_.invalid;
    } else if (std::abs(u_k) <= cfg_.u_gate) {
      ++stats_.gated;
    } else {
      update(y_k1);
      updated = true;
    }
    for (int j = na_ - 1; j > 0; --j) {
      yh_[j] = yh_[j - 1];
      yv_[j] = yv_[j - 1];
    }
    yh_[0] = y_k1;
    yv_[0] = valid;
    return updated;
  }

  /// Size of the raw state: theta, P (column-major), Qth, Reps.
  static constexpr int state_size() { return NP + NP * NP + NP + 1; }
  // Offsets of P, Qth and Reps in the raw state.
  static constexpr std::ptrdiff_t kP = NP;
  static constexpr std::ptrdiff_t kQ =
      static_cast<std::ptrdiff_t>(NP) + static_cast<std::ptrdiff_t>(NP) * NP;
  static constexpr std::ptrdiff_t kR = kQ + NP;
  /// Writes the raw state to out[0..state_size()) (no allocation: for the real-time loop).
  void write_state(double* out) const {
    Eigen::Map<Vec>{out} = theta_;
    Eigen::Map<Mat>{out + kP} = P_;
    Eigen::Map<Vec>{out + kQ} = qth_;
    out[kR] = reps_;
  }
  void read_state(const double* in) {
    theta_ = Eigen::Map<const Vec>(in);
    P_ = Eigen::Map<const Mat>(in + kP);
    qth_ = Eigen::Map<const Vec>(in + kQ);
    reps_ = in[kR];
  }

  /// y^(k+1 | u) after step(u(k-1), y(k)): the regressor with u(k) = u and the current theta
  /// (the within-trial correction, spec section 9). No allocation.
  double predict_next(double u) const noexcept {
    double y = theta_(NP - 1);
    for (int j = 0; j < na_; ++j) y += theta_(j) * yh_[j];
    y += theta_(na_) * u;
    for (int j = 1; j < nb_; ++j) y += theta_(na_ + j) * uh_[j - 1];
    return y;
  }
  double input_gain() const noexcept { return theta_(na_); }  ///< b^_1

  const Vec& theta() const { return theta_; }
  const Mat& covariance() const { return P_; }
  const Vec& qth() const { return qth_; }
  const Vec& scale() const { return scale_; }
  double reps() const { return reps_; }
  const ParameterFilterStats& stats() const { return stats_; }
  ArxModel model() const { return ArxModel::from_theta(na_, nb_, theta_.data()); }
  int na() const { return na_; }
  int nb() const { return nb_; }

 private:
  void update(double y_k1) {
    Vec phi;
    for (int j = 0; j < na_; ++j) phi(j) = yh_[j];
    for (int j = 0; j < nb_; ++j) phi(na_ + j) = uh_[j];
    phi(NP - 1) = 1.0;
    const Mat Pm = P_ + Mat(qth_.asDiagonal());  // (13)
    const double nu = y_k1 - phi.dot(theta_);
    const Vec h = Pm * phi;
    const double s = phi.dot(h);
    const double S = s + reps_;
    const Vec K = h / S;  // (14)
    theta_ += K * nu;     // (15)
    const Mat IKH = Mat::Identity() - K * phi.transpose();
    P_ = IKH * Pm * IKH.transpose() + (reps_ * K) * K.transpose();
    P_ = 0.5 * (P_ + P_.transpose());
    // (16): covariance matching with forgetting factors, floors and clips.
    reps_ = cfg_.beta * reps_ + (1.0 - cfg_.beta) * std::max(nu * nu - s, cfg_.reps_min);
    const Vec Knu = K * nu;
    qth_ = (cfg_.alpha * qth_ + (1.0 - cfg_.alpha) * Knu.cwiseAbs2())
               .cwiseMax(qth_min_)
               .cwiseMin(qth_max_);
    ++stats_.updates;
    stats_.innovation = nu;
    stats_.innovation_variance = S;
  }

  int na_;
  int nb_;
  ParameterFilterConfig cfg_;
  Vec scale_ = Vec::Zero();
  Vec trial_var_ = Vec::Zero();
  Vec qth_min_ = Vec::Zero();
  Vec qth_max_ = Vec::Zero();
  Vec qth_ = Vec::Zero();
  Vec theta_ = Vec::Zero();
  Mat P_ = Mat::Zero();
  double reps_ = 0.0;
  std::array<double, kMaxNa> yh_{};
  std::array<bool, kMaxNa> yv_{};
  std::array<double, kMaxNb> uh_{};
  ParameterFilterStats stats_;
};

/// Run-time orders: holds the ArxParameterFilter<na + nb + 1> that fits. Dynamic-size views
/// (theta_vector, covariance_matrix) allocate and are for the slow side only.
class ParameterFilter {
 public:
  ParameterFilter(const ArxModel& nominal, const ParameterFilterConfig& config);

  bool step(double u_k, double y_k1, bool valid = true) {
    return std::visit([&](auto& f) { return f.step(u_k, y_k1, valid); }, impl_);
  }
  /// Start of a trial at the predicted model (P inflated, see the header comment).
  void begin_trial(const ArxModel& prior, double y0, bool y0_valid = true);
  ArxModel model() const {
    return std::visit([](const auto& f) { return f.model(); }, impl_);
  }
  double reps() const {
    return std::visit([](const auto& f) { return f.reps(); }, impl_);
  }
  double predict_next(double u) const noexcept {
    return std::visit([&](const auto& f) { return f.predict_next(u); }, impl_);
  }
  double input_gain() const noexcept {
    return std::visit([](const auto& f) { return f.input_gain(); }, impl_);
  }
  const ParameterFilterStats& stats() const {
    return std::visit([](const auto& f) -> const ParameterFilterStats& { return f.stats(); },
                      impl_);
  }
  int parameter_count() const { return na_ + nb_ + 1; }
  int na() const { return na_; }
  int nb() const { return nb_; }
  /// The raw state (theta, P, Qth, Reps) for persistence and for the loop's trial-start
  /// snapshot: write_state/read_state do not allocate; out must hold state_size() doubles.
  int state_size() const {
    return std::visit([](const auto& f) { return f.state_size(); }, impl_);
  }
  void write_state(double* out) const {
    std::visit([&](const auto& f) { f.write_state(out); }, impl_);
  }
  void read_state(const double* in) {
    std::visit([&](auto& f) { f.read_state(in); }, impl_);
  }
  Eigen::VectorXd theta_vector() const;
  Eigen::MatrixXd covariance_matrix() const;
  Eigen::VectorXd qth_vector() const;

 private:
  int na_;
  int nb_;
  std::variant<ArxParameterFilter<3>, ArxParameterFilter<4>, ArxParameterFilter<5>,
               ArxParameterFilter<6>, ArxParameterFilter<7>>
      impl_;
};

}  // namespace akfilc

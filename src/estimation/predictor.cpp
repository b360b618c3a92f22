#include <cmath>
#include <limits>
#include <stdexcept>

#include <akfilc/estimation/predictor.hpp>

namespace akfilc {

PredictorKind parse_predictor(const std::string& name) {
  if (name == "hold") return PredictorKind::hold;
  if (name == "trend") return PredictorKind::trend;
  if (name == "auto") return PredictorKind::automatic;
  throw std::invalid_argument("unknown predictor '" + name + "' (expected hold, trend or auto)");
}

std::string to_string(PredictorKind kind) {
  switch (kind) {
    case PredictorKind::hold:
      return "hold";
    case PredictorKind::trend:
      return "trend";
    case PredictorKind::automatic:
      return "auto";
  }
  return "?";
}

namespace {

constexpr int kAll = 3;       ///< the trend of rho, beta and o
constexpr int kResponse = 4;  ///< the response trend

/// Which quantities [rho, beta, o] candidate c extrapolates.
bool extrapolates(int candidate, int quantity) {
  switch (candidate) {
    case 1:
      return quantity == 2;
    case 2:
      return quantity >= 1;
    case 3:
      return true;
    default:
      return false;
  }
}

double pole_scale(const ArxModel& m) {
  return m.na == 1 ? m.a[0] : spectral_radius(m);
}

double gain(const ArxModel& m) {
  double s = 0.0;
  for (int j = 0; j < m.nb; ++j) s += m.b[j];
  return s;
}

/// m with its poles scaled to pole scale rho, its gain to beta, and offset o.
ArxModel rescaled(const ArxModel& m, double rho, double beta, double o) {
  ArxModel out = m;
  if (m.na == 1) {
    out.a[0] = rho;  // exactly the spec's trend of a
  } else if (const double r = pole_scale(m); r > 1e-12) {
    double f = 1.0;
    for (int j = 0; j < m.na; ++j) out.a[j] = m.a[j] * (f *= rho / r);
  }
  if (m.nb == 1) {
    out.b[0] = beta;
  } else if (const double g = gain(m); std::abs(g) > 0.0) {
    for (int j = 0; j < m.nb; ++j) out.b[j] = m.b[j] * (beta / g);
  }
  out.set_offset(o);  // gamma = (1 - sum a) o
  return out;
}

}  // namespace

Predictor::Predictor(PredictorKind kind, const ArxModel& nominal, const PredictorConfig& config)
    : kind_(kind),
      nominal_(nominal),
      cfg_(config),
      current_(nominal),
      previous_(nominal),
      prediction_(nominal),
      choice_(kind == PredictorKind::trend ? kAll : 0) {
  const Eigen::Vector3d q = quantities(nominal);
  scale_ << std::abs(q(0)), std::abs(q(1)), 1e-3;
  candidates_.fill(nominal);
  j_.fill(0.0);
}

Eigen::Vector3d Predictor::quantities(const ArxModel& m) const {
  return {pole_scale(m), gain(m), m.offset()};
}

// Variances of [rho, beta, o] from the filter's covariance of theta (delta method: drho/da by
// central differences for na > 1; do/da_j = o / (1 - sum a), do/dgamma = 1 / (1 - sum a)).
Eigen::Vector3d Predictor::variances(const TrialEstimate& e) const {
  const ArxModel& m = e.model;
  const int n = m.parameter_count();
  if (e.covariance.rows() != n) return Eigen::Vector3d::Zero();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, n);
  if (m.na == 1) {
    J(0, 0) = 1.0;
  } else {
    for (int j = 0; j < m.na; ++j) {
      ArxModel up = m;
      ArxModel down = m;
      const double h = 1e-7 * std::max(1.0, std::abs(m.a[j]));
      up.a[j] += h;
      down.a[j] -= h;
      J(0, j) = (pole_scale(up) - pole_scale(down)) / (2.0 * h);
    }
  }
  for (int j = 0; j < m.nb; ++j) J(1, m.na + j) = 1.0;
  const double den = 1.0 - m.sum_a();
  if (std::abs(den) > 1e-9) {
    for (int j = 0; j < m.na; ++j) J(2, j) = m.offset() / den;
    J(2, n - 1) = 1.0 / den;
  }
  return (J * e.covariance * J.transpose()).diagonal();
}

void Predictor::observe(const TrialEstimate& estimate, const TrialSignals* signals,
                        const std::array<double, kCandidates>* tracking) {
  // Score the predictions made for this trial, once the trend has a rate: by the tracking they
  // gave where the learner measured it, else by the output they predicted.
  if (observations_ >= 2 && tracking != nullptr) {
    add_scores(*tracking);
  } else if (signals != nullptr && observations_ >= 2 &&
             prev_y_.size() == signals->measured.size()) {
    score(*signals);
  }
  remember(signals);
  update_trend(quantities(estimate.model), variances(estimate));
  ++observations_;
  previous_ = current_;
  current_ = estimate.model;
  if (kind_ == PredictorKind::automatic && scored_ >= cfg_.min_evidence) decide();
  update_prediction();
}

// What the law predicts for this trial from the last one: y^ = y_{i-1} + (G^_c u_i + d^_c) -
// (G^_{i-1} u_{i-1} + d^_{i-1}), the candidate's model replayed with this trial's input against
// the model of the trial before. What all candidates get wrong alike (the part of the output
// the model never explains, which ILC learns anyway) cancels; what remains is how well each
// predicted the change.
void Predictor::score(const TrialSignals& s) {
  const Eigen::Index N = s.applied.size();
  if (s.measured.size() != N + 1) return;
  const Eigen::VectorXd base = prev_y_.tail(N) - simulate(current_, s.x0, prev_u_);
  std::array<double, kCandidates> mse{};
  for (int c = 0; c < kCandidates; ++c) {
    const Eigen::VectorXd e =
        s.measured.tail(N) - (base + forecast_response(forecast_of(c), s.x0, s.applied));
    int n = 0;
    const double m =
        valid_mean_square(e, s.valid, prev_valid_.empty() ? nullptr : prev_valid_.data(), &n);
    mse[c] = n > 0 ? m : 0.0;  // no sample valid in both trials: every candidate alike
  }
  add_scores(mse);
}

double valid_mean_square(const Eigen::VectorXd& e, const std::uint8_t* valid,
                         const std::uint8_t* also_valid, int* count) {
  double sum = 0.0;
  int n = 0;
  for (Eigen::Index k = 0; k < e.size(); ++k) {
    if ((valid != nullptr && valid[k + 1] == 0) ||
        (also_valid != nullptr && also_valid[k + 1] == 0))
      continue;
    sum += e(k) * e(k);
    ++n;
  }
  if (count != nullptr) *count = n;
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

void Predictor::add_scores(const std::array<double, kCandidates>& mse) {
  weight_sum_ = cfg_.forgetting * weight_sum_ + 1.0;
  for (int c = 0; c < kCandidates; ++c) {
    const double m = std::isfinite(mse[c]) ? mse[c] : std::numeric_limits<double>::max();
    // Bias-corrected exponentially weighted mean: early scores are plain averages.
    j_[c] += (m - j_[c]) / weight_sum_;
  }
  ++scored_;
}

void Predictor::remember(const TrialSignals* s) {
  if (s == nullptr) {
    prev_u_.resize(0);
    prev_y_.resize(0);
    prev_valid_.clear();
    return;
  }
  prev_u_ = s->applied;
  prev_y_ = s->measured;
  prev_valid_.clear();
  if (s->valid != nullptr) {
    prev_valid_.assign(s->valid, s->valid + s->measured.size());
  }
}

// One constant-velocity Kalman filter per quantity.
void Predictor::update_trend(const Eigen::Vector3d& z, const Eigen::Vector3d& var) {
  for (int j = 0; j < kQuantities; ++j) {
    const double acc = j == 2 ? cfg_.acc_offset_std : cfg_.acc_std * scale_(j);
    const double rate0 = j == 2 ? cfg_.rate0_offset_std : cfg_.rate0_std * scale_(j);
    const double r = std::max(var(j), 1e-300);
    auto& x = x_[j];
    auto& P = P_[j];
    if (observations_ == 0) {
      x << z(j), 0.0;
      P << r, 0.0, 0.0, rate0 * rate0;
      continue;
    }
    Eigen::Matrix2d F;
    F << 1.0, 1.0, 0.0, 1.0;
    const Eigen::Vector2d G(0.5, 1.0);
    x = F * x;
    P = F * P * F.transpose() + (acc * acc) * G * G.transpose();
    const double S = P(0, 0) + r;
    const Eigen::Vector2d K = P.col(0) / S;
    x += K * (z(j) - x(0));
    P = (Eigen::Matrix2d::Identity() - K * Eigen::RowVector2d(1.0, 0.0)) * P;
    P = 0.5 * (P + P.transpose());
  }
}

// Candidates ordered by how much they extrapolate: more needs clear evidence, less is preferred.
void Predictor::decide() {
  int best = choice_;
  for (int c = 0; c < kCandidates; ++c) {
    if (c == choice_) continue;
    const double bar = c > choice_ ? cfg_.switch_on * j_[choice_] : j_[choice_] / cfg_.switch_off;
    if (j_[c] < bar && (best == choice_ || j_[c] < j_[best])) best = c;
  }
  choice_ = best;
}

ArxModel Predictor::candidate_model(int candidate) const {
  const Eigen::Vector3d hold = quantities(current_);
  Eigen::Vector3d p;
  for (int j = 0; j < kQuantities; ++j) {
    p(j) = extrapolates(candidate, j) ? x_[j](0) + x_[j](1) : hold(j);
  }
  return rescaled(current_, p(0), p(1), p(2));
}

// The response trend extrapolates only between two estimates that both pass the guard (before the
// second estimate previous_ is the nominal model, and the trend waits for it).
Forecast Predictor::forecast_of(int candidate) const {
  Forecast f{candidates_[candidate], candidates_[candidate], 0.0};
  if (candidate == kResponse && observations_ >= 2 &&
      model_problem(current_, nominal_, cfg_.guard()).empty() &&
      model_problem(previous_, nominal_, cfg_.guard()).empty()) {
    f.previous = previous_;
    f.extrapolation = 1.0;
  }
  return f;
}

void Predictor::update_prediction() {
  const ArxModel fallback =
      model_problem(current_, nominal_, cfg_.guard()).empty() ? current_ : nominal_;
  for (int c = 0; c < kCandidates; ++c) {
    const ArxModel m = candidate_model(c);
    const std::string problem = model_problem(m, nominal_, cfg_.guard());
    candidates_[c] = problem.empty() ? m : fallback;
    if (c == choice_ && !problem.empty()) {
      ++guarded_;
      guard_reason_ = problem;
    }
  }
  prediction_ = candidates_[choice_];
}

std::array<double, Predictor::kCandidates> Predictor::scores() const {
  std::array<double, kCandidates> out{};
  for (int c = 0; c < kCandidates; ++c)
    out[c] = scored_ > 0 ? std::sqrt(j_[c]) : std::numeric_limits<double>::quiet_NaN();
  return out;
}

std::vector<double> Predictor::rates() const {
  return {x_[0](1), x_[1](1), x_[2](1)};
}

std::string Predictor::describe() const {
  static const char* const kLabels[kCandidates] = {"hold", "trend:o", "trend:gain,o",
                                                   "trend:pole,gain,o", "trend:response"};
  if (kind_ != PredictorKind::automatic) return to_string(kind_);
  return std::string("auto(") + kLabels[choice_] + ")";
}

}  // namespace akfilc

#include <cmath>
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

Predictor::Predictor(PredictorKind kind, const ArxModel& nominal, const PredictorConfig& config)
    : kind_(kind),
      nominal_(nominal),
      cfg_(config),
      np_(nominal.parameter_count()),
      scale_(np_),
      current_(nominal),
      prediction_(nominal),
      x_(static_cast<std::size_t>(np_), Eigen::Vector2d::Zero()),
      P_(static_cast<std::size_t>(np_), Eigen::Matrix2d::Zero()),
      j_hold_(static_cast<std::size_t>(np_), 0.0),
      j_trend_(static_cast<std::size_t>(np_), 0.0),
      use_trend_(static_cast<std::size_t>(np_), kind == PredictorKind::trend) {
  double amax = 0.0;
  double bmax = 0.0;
  for (int j = 0; j < nominal.na; ++j) amax = std::max(amax, std::abs(nominal.a[j]));
  for (int j = 0; j < nominal.nb; ++j) bmax = std::max(bmax, std::abs(nominal.b[j]));
  for (int j = 0; j < nominal.na; ++j)
    scale_(j) = nominal.a[j] != 0.0 ? std::abs(nominal.a[j]) : amax;
  for (int j = 0; j < nominal.nb; ++j) {
    scale_(nominal.na + j) = nominal.b[j] != 0.0 ? std::abs(nominal.b[j]) : bmax;
  }
  scale_(np_ - 1) = 1e-3;  // offsets are scored in mm
  hold_pred_ = physical(nominal);
  trend_pred_ = hold_pred_;
}

Eigen::VectorXd Predictor::physical(const ArxModel& m) const {
  Eigen::VectorXd p(np_);
  for (int j = 0; j < m.na; ++j) p(j) = m.a[j];
  for (int j = 0; j < m.nb; ++j) p(m.na + j) = m.b[j];
  p(np_ - 1) = m.offset();
  return p;
}

ArxModel Predictor::from_physical(const Eigen::VectorXd& p) const {
  ArxModel m = nominal_;
  for (int j = 0; j < m.na; ++j) m.a[j] = p(j);
  for (int j = 0; j < m.nb; ++j) m.b[j] = p(m.na + j);
  m.set_offset(p(np_ - 1));  // gamma = (1 - sum a) o
  return m;
}

void Predictor::observe(const TrialEstimate& estimate) {
  const ArxModel& m = estimate.model;
  const Eigen::VectorXd z = physical(m);
  // Variance of each physical parameter from the filter's covariance of theta (delta method for
  // o = gamma / (1 - sum a): do/da_j = o / (1 - sum a), do/dgamma = 1 / (1 - sum a)).
  Eigen::VectorXd var = Eigen::VectorXd::Zero(np_);
  if (estimate.covariance.rows() == np_) {
    Eigen::MatrixXd J = Eigen::MatrixXd::Identity(np_, np_);
    const double den = 1.0 - m.sum_a();
    if (std::abs(den) > 1e-9) {
      for (int j = 0; j < m.na; ++j) J(np_ - 1, j) = m.offset() / den;
      J(np_ - 1, np_ - 1) = 1.0 / den;
    }
    var = (J * estimate.covariance * J.transpose()).diagonal();
  }

  // Score both predictors on this trial (one-trial-ahead errors), once trend has a rate.
  if (observations_ >= 2) {
    const double lambda = cfg_.forgetting;
    weight_sum_ = lambda * weight_sum_ + 1.0;
    for (int j = 0; j < np_; ++j) {
      const double eh = (z(j) - hold_pred_(j)) / scale_(j);
      const double et = (z(j) - trend_pred_(j)) / scale_(j);
      // Bias-corrected exponentially weighted means: early scores are plain averages.
      j_hold_[j] += (eh * eh - j_hold_[j]) / weight_sum_;
      j_trend_[j] += (et * et - j_trend_[j]) / weight_sum_;
    }
    ++scored_;
  }

  // Trend: one constant-velocity Kalman filter per parameter.
  for (int j = 0; j < np_; ++j) {
    const double acc = j == np_ - 1 ? cfg_.acc_offset_std : cfg_.acc_std * scale_(j);
    const double rate0 = j == np_ - 1 ? cfg_.rate0_offset_std : cfg_.rate0_std * scale_(j);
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
  ++observations_;
  current_ = m;

  if (kind_ == PredictorKind::automatic && scored_ >= cfg_.min_evidence) {
    for (int j = 0; j < np_; ++j) {
      if (!use_trend_[j] && j_trend_[j] < cfg_.switch_on * j_hold_[j]) use_trend_[j] = true;
      if (use_trend_[j] && j_trend_[j] > cfg_.switch_off * j_hold_[j]) use_trend_[j] = false;
    }
  }
  update_prediction();
}

void Predictor::update_prediction() {
  hold_pred_ = physical(current_);
  for (int j = 0; j < np_; ++j) trend_pred_(j) = x_[j](0) + x_[j](1);
  Eigen::VectorXd p(np_);
  for (int j = 0; j < np_; ++j) p(j) = use_trend_[j] ? trend_pred_(j) : hold_pred_(j);
  ArxModel next = from_physical(p);
  if (!next.is_stable()) {
    ++guarded_;
    next = current_.is_stable() ? current_ : nominal_;
  }
  prediction_ = next;
}

std::vector<double> Predictor::rates() const {
  std::vector<double> r(static_cast<std::size_t>(np_));
  for (int j = 0; j < np_; ++j) r[j] = x_[j](1);
  return r;
}

namespace {
void put_model(std::vector<double>& out, const ArxModel& m) {
  double t[kMaxParams];
  m.to_theta(t);
  out.insert(out.end(), t, t + m.parameter_count());
}
ArxModel get_model(const ArxModel& shape, const double*& in) {
  ArxModel m = ArxModel::from_theta(shape.na, shape.nb, in);
  in += shape.parameter_count();
  return m;
}
}  // namespace

// Layout: observations, scored, guarded, weight_sum, current theta, prediction theta, then per
// parameter: x (2), P (4), hold_pred, trend_pred, j_hold, j_trend, use_trend.
std::vector<double> Predictor::export_state() const {
  std::vector<double> out{static_cast<double>(observations_), static_cast<double>(scored_),
                          static_cast<double>(guarded_), weight_sum_};
  put_model(out, current_);
  put_model(out, prediction_);
  for (int j = 0; j < np_; ++j) {
    out.insert(out.end(),
               {x_[j](0), x_[j](1), P_[j](0, 0), P_[j](0, 1), P_[j](1, 0), P_[j](1, 1),
                hold_pred_(j), trend_pred_(j), j_hold_[j], j_trend_[j], use_trend_[j] ? 1.0 : 0.0});
  }
  return out;
}

void Predictor::import_state(const std::vector<double>& s) {
  const std::size_t need =
      4 + 2 * static_cast<std::size_t>(np_) + 11 * static_cast<std::size_t>(np_);
  if (s.size() != need) {
    throw std::invalid_argument("predictor state has " + std::to_string(s.size()) +
                                " values, expected " + std::to_string(need));
  }
  const double* in = s.data();
  observations_ = static_cast<int>(in[0]);
  scored_ = static_cast<int>(in[1]);
  guarded_ = static_cast<int>(in[2]);
  weight_sum_ = in[3];
  in += 4;
  current_ = get_model(nominal_, in);
  prediction_ = get_model(nominal_, in);
  for (int j = 0; j < np_; ++j) {
    x_[j] << in[0], in[1];
    P_[j] << in[2], in[3], in[4], in[5];
    hold_pred_(j) = in[6];
    trend_pred_(j) = in[7];
    j_hold_[j] = in[8];
    j_trend_[j] = in[9];
    use_trend_[j] = in[10] != 0.0;
    in += 11;
  }
}

std::string Predictor::describe() const {
  if (kind_ != PredictorKind::automatic) return to_string(kind_);
  std::string names;
  for (int j = 0; j < np_; ++j) {
    if (!use_trend_[j]) continue;
    if (!names.empty()) names += ",";
    if (j < nominal_.na) {
      names += "a" + std::to_string(j + 1);
    } else if (j < nominal_.na + nominal_.nb) {
      names += "b" + std::to_string(j - nominal_.na + 1);
    } else {
      names += "o";
    }
  }
  return names.empty() ? "auto(hold)" : "auto(trend:" + names + ")";
}

}  // namespace akfilc

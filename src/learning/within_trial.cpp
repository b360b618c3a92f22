#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <akfilc/estimation/structure_check.hpp>
#include <akfilc/learning/within_trial.hpp>

namespace akfilc {

WithinTrialMode parse_within_trial_mode(const std::string& s) {
  if (s == "off") return WithinTrialMode::off;
  if (s == "inverse") return WithinTrialMode::inverse;
  throw std::invalid_argument("unknown within-trial mode '" + s + "' (expected off or inverse)");
}

std::string to_string(WithinTrialMode m) {
  return m == WithinTrialMode::inverse ? "inverse" : "off";
}

// ---- the loop side -------------------------------------------------------------------------

void WithinTrialCorrection::begin_trial(const CorrectionPlan& plan, double max_abs_u_ff) noexcept {
  plan_ = plan;
  max_u_ff_ = std::isfinite(max_abs_u_ff) ? max_abs_u_ff : 0.0;
  residual_ewma_ = 0.0;
  clip_ewma_ = 0.0;
  last_updates_ = 0;
  report_ = {};
}

bool WithinTrialCorrection::guard_trips(int k, double e_now,
                                        const ParameterFilter& filter) noexcept {
  // The one-step residual against its expected variance (nu^2 / S ~ 1 while the model explains
  // the data), smoothed over about ten samples so that one outlier does not cut.
  const ParameterFilterStats& st = filter.stats();
  if (st.updates > last_updates_ && st.innovation_variance > 0.0) {
    const double z2 = st.innovation * st.innovation / st.innovation_variance;
    residual_ewma_ = 0.9 * residual_ewma_ + 0.1 * z2;
    report_.peak_residual = std::max(report_.peak_residual, residual_ewma_);
  }
  last_updates_ = st.updates;
  // A correction pinned at its clip for most of the last ten samples: the loop fights the plant.
  // The error limit is of y(start + 1) on, the samples the correction acts on (learn_trial).
  return residual_ewma_ > plan_.residual_limit || clip_ewma_ > 0.5 ||
         (k > plan_.start_sample && std::abs(e_now) > plan_.error_limit);
}

double WithinTrialCorrection::input(int k, double u_ff, double r_next, double e_now, bool y_valid,
                                    const ParameterFilter& filter) noexcept {
  if (plan_.gain <= 0.0 || report_.cut || k < plan_.start_sample || !y_valid) return u_ff;
  if (guard_trips(k, e_now, filter)) {
    report_.cut = true;
    report_.cut_sample = k;
    return u_ff;
  }
  const double b1 = filter.input_gain();
  if (!(std::abs(b1) > 1e-12)) return u_ff;
  const double limit = plan_.clip * max_u_ff_;
  double du = plan_.gain * (r_next - filter.predict_next(u_ff)) / b1;
  if (!std::isfinite(du)) return u_ff;
  const bool clipped = std::abs(du) >= limit;
  if (clipped) {
    du = std::copysign(limit, du);
    ++report_.clipped;
  }
  clip_ewma_ = 0.9 * clip_ewma_ + (clipped ? 0.1 : 0.0);
  report_.peak_clipping = std::max(report_.peak_clipping, clip_ewma_);
  ++report_.active;
  if (max_u_ff_ > 0.0) report_.max_share = std::max(report_.max_share, std::abs(du) / max_u_ff_);
  return u_ff + du;
}

// ---- the learner side ----------------------------------------------------------------------

namespace {
constexpr std::size_t kRecentTrials = 5;  // the growth test's memory
// Creeping growth: this many corrected trials in a row, each worse than the one before, and
// error_growth worse in all: a trial-domain map above 1 that the check on the model could not see
// (an unmodelled delay measured 1.15-1.2x per trial). The gain is halved and capped there; after
// an in-trial cut (the model has been shown wrong) the correction goes off for good.
constexpr int kCreepTrials = 5;
constexpr int kMapPoints = 256;  // frequencies of the map check, in (0, pi]
}  // namespace

CorrectionPlanner::CorrectionPlanner(WithinTrialConfig config, Weights weights, double period)
    : cfg_(config),
      weights_(weights),
      pole_(config.filter_cutoff > 0.0
                ? std::exp(-2.0 * std::numbers::pi * config.filter_cutoff * period)
                : 0.0),
      gain_(config.gain),
      ceiling_(config.gain) {}

double CorrectionPlanner::map_peak(const ArxModel& m, double g, bool filtered) const {
  using C = std::complex<double>;
  double peak = 0.0;
  for (int i = 1; i <= kMapPoints; ++i) {
    const double w = std::numbers::pi * i / kMapPoints;
    const C zi = std::polar(1.0, -w);  // z^-1
    C A = 1.0;
    C B = 0.0;
    C Bt = 0.0;  // B / (b_1 z^-1)
    C zp = 1.0;
    for (int j = 0; j < std::max(m.na, m.nb); ++j) {
      if (j < m.nb) Bt += m.b[j] / m.b[0] * zp;
      zp *= zi;
      if (j < m.na) A -= m.a[j] * zp;
      if (j < m.nb) B += m.b[j] * zp;
    }
    // F of spec section 9: what the correction makes of u_ff in the trial domain.
    const C F = (1.0 - g) * A / ((1.0 - g) * A + g * Bt);
    // Where the rho-limited law barely learns, u_ff,{i+1} ~ (1 - L G) F u_ff,i.
    const double G2 = std::norm(B / A);
    double map = std::abs(F) * weights_.rho / (weights_.rho + weights_.q * G2);
    if (filtered) map *= (1.0 - pole_) * (1.0 - pole_) / std::norm(1.0 - pole_ * zi);
    peak = std::max(peak, map);
  }
  return peak;
}

void CorrectionPlanner::guard(const ErrorStats& error, const CorrectionReport& report) {
  if (!std::isfinite(error.norm)) return;
  if (plan_.gain > 0.0) {
    // Against the median of the trials since the last intervention: one lucky trial must not make
    // noise look like growth, and one change of the plant must not count again and again.
    std::vector<double> sorted = recent_norms_;
    std::sort(sorted.begin(), sorted.end());
    const double median =
        sorted.empty() ? std::numeric_limits<double>::infinity() : sorted[sorted.size() / 2];
    // Growth the correction reduced (on the trial's model) is the plant's, not the correction's.
    const bool helped = report.uncorrected_norm > error.norm;
    const bool grew = error.norm > cfg_.error_growth * median && !helped;
    creep_ = error.norm > last_norm_ ? creep_ + 1 : 0;
    if (creep_ == 0) creep_from_ = error.norm;
    // Growth the correction reduced is the plant's here too: a sensor's drift grows the error
    // trial after trial whatever the correction does.
    const bool creeping =
        creep_ >= kCreepTrials && error.norm > cfg_.error_growth * creep_from_ && !helped;
    if (report.cut) {
      // The loop fought the plant: the correction is not for this machine, at any gain. Off for
      // good, until a reset of learning (docs/algorithm.md 9).
      ++counters_.cuts;
      ++counters_.backoffs;
      counters_.disabled = true;
    } else if (creeping) {
      ++counters_.backoffs;
      gain_ = ceiling_ = 0.5 * plan_.gain;
      creep_ = 0;
      creep_from_ = error.norm;
      if (gain_ < cfg_.min_gain) counters_.disabled = true;
    } else if (grew) {
      gain_ = std::min(0.5 * gain_, ceiling_);
      ++counters_.backoffs;
      if (gain_ < cfg_.min_gain) counters_.disabled = true;
      recent_norms_.clear();
    } else if (error.norm <= median) {
      gain_ = std::min(ceiling_, gain_ * cfg_.recovery);  // only while the error does not rise
    }
  }
  last_norm_ = error.norm;
  recent_norms_.push_back(error.norm);
  if (recent_norms_.size() > kRecentTrials) recent_norms_.erase(recent_norms_.begin());
  // From the first corrected trial on (trial 0's, with u = 0, would set no limit for the next
  // five), uncorrected trials too (the limit follows the plant), but not a cut trial's (above
  // the limit by construction).
  if ((report.active > 0 || !recent_max_.empty()) && !report.cut && std::isfinite(error.max_abs))
    recent_max_.push_back(error.max_abs);
  if (recent_max_.size() > kRecentTrials) recent_max_.erase(recent_max_.begin());
}

void CorrectionPlanner::judge_structure(const Eigen::VectorXd& y, const Eigen::VectorXd& u,
                                        const std::uint8_t* valid, int na, int nb) {
  if (!needs_structure_check()) return;
  const StructureVerdict v =
      check_structure(y, u, valid, na, nb, cfg_.start_sample, cfg_.structure_limit);
  if (!v.checked) return;  // trial 0 (u = 0) or too many lost samples: the next trial is judged
  counters_.structure_excess = v.excess;
  counters_.structure_lag = v.lag;
  if (!v.adequate) counters_.disabled = true;
}

const CorrectionPlan& CorrectionPlanner::plan_next(const ErrorStats& error,
                                                   const CorrectionReport& report,
                                                   const ArxModel& next, Eigen::VectorXd& u_next) {
  guard(error, report);
  plan_ = {};
  if (!enabled() || counters_.disabled || needs_structure_check() || next.b[0] == 0.0) return plan_;
  // The largest gain (halving from the guard's) whose trial-domain map stays below the limit,
  // without the robustness filter if it can.
  bool filtered = false;
  double g = gain_;
  for (; g >= cfg_.min_gain; g *= 0.5) {
    if (map_peak(next, g, false) <= cfg_.map_limit) break;
    if (pole_ > 0.0 && map_peak(next, g, true) <= cfg_.map_limit) {
      filtered = true;
      break;
    }
  }
  if (g < gain_) ++counters_.map_reductions;
  if (g < cfg_.min_gain) return plan_;
  if (filtered) {
    zero_phase_lowpass(u_next, pole_);
    ++counters_.filtered;
  }
  plan_.gain = g;
  plan_.clip = cfg_.clip;
  plan_.start_sample = cfg_.start_sample;
  plan_.residual_limit = cfg_.residual_limit;
  // Against the largest error of the recent trials: after one lucky trial a plant's ordinary
  // step must not look like a loop fighting it.
  const double recent =
      recent_max_.empty() ? 0.0 : *std::max_element(recent_max_.begin(), recent_max_.end());
  plan_.error_limit =
      recent > 0.0 ? cfg_.cut_error * recent : std::numeric_limits<double>::infinity();
  return plan_;
}

std::vector<double> CorrectionPlanner::export_state() const {
  const auto finite_or = [](double v) { return std::isfinite(v) ? v : -1.0; };
  std::vector<double> s = {gain_,
                           counters_.disabled ? 1.0 : 0.0,
                           static_cast<double>(counters_.backoffs),
                           static_cast<double>(counters_.cuts),
                           static_cast<double>(counters_.map_reductions),
                           static_cast<double>(counters_.filtered),
                           plan_.gain,
                           plan_.clip,
                           static_cast<double>(plan_.start_sample),
                           finite_or(plan_.residual_limit),
                           finite_or(plan_.error_limit),
                           ceiling_,
                           static_cast<double>(creep_),
                           creep_from_,
                           finite_or(last_norm_)};
  s.insert(s.end(), recent_norms_.begin(), recent_norms_.end());
  // Norms are never negative: -1 marks where the recent maxima start (absent in older states).
  s.push_back(-1.0);
  s.insert(s.end(), recent_max_.begin(), recent_max_.end());
  // -2 marks the structure check: judged (0, 1), excess, lag (absent in older states: judged
  // again on the next uncorrected trial).
  const bool judged = !std::isnan(counters_.structure_excess);
  s.insert(s.end(), {-2.0, judged ? 1.0 : 0.0, judged ? counters_.structure_excess : 0.0,
                     static_cast<double>(counters_.structure_lag)});
  return s;
}

void CorrectionPlanner::import_state(const std::vector<double>& stored) {
  constexpr std::size_t kFixed = 15;
  // The structure check's tail [-2, judged, excess, lag] (absent in older states).
  const std::size_t n = stored.size();
  const bool tail = n >= kFixed + 4 && stored[n - 4] == -2.0;
  const std::vector<double> s(stored.begin(), stored.end() - (tail ? 4 : 0));
  const auto mark = std::find(s.begin() + std::min(kFixed, s.size()), s.end(), -1.0);
  const auto norms = static_cast<std::size_t>(mark - s.begin()) - std::min(kFixed, s.size());
  const std::size_t maxima = mark == s.end() ? 0 : static_cast<std::size_t>(s.end() - mark - 1);
  if (s.size() < kFixed || norms > kRecentTrials || maxima > kRecentTrials)
    throw std::invalid_argument("stored within-trial state has " + std::to_string(n) + " numbers");
  const auto inf_if_negative = [](double v) {
    return v < 0.0 ? std::numeric_limits<double>::infinity() : v;
  };
  gain_ = s[0];
  counters_.disabled = s[1] != 0.0;
  counters_.backoffs = static_cast<int>(s[2]);
  counters_.cuts = static_cast<int>(s[3]);
  counters_.map_reductions = static_cast<int>(s[4]);
  counters_.filtered = static_cast<int>(s[5]);
  plan_.gain = s[6];
  plan_.clip = s[7];
  plan_.start_sample = static_cast<int>(s[8]);
  plan_.residual_limit = inf_if_negative(s[9]);
  plan_.error_limit = inf_if_negative(s[10]);
  ceiling_ = s[11];
  creep_ = static_cast<int>(s[12]);
  creep_from_ = s[13];
  last_norm_ = inf_if_negative(s[14]);
  recent_norms_.assign(s.begin() + kFixed, mark);
  recent_max_.assign(mark == s.end() ? s.end() : mark + 1, s.end());
  counters_.structure_excess = std::numeric_limits<double>::quiet_NaN();
  counters_.structure_lag = 0;
  // A verdict whose numbers are not what export_state writes counts as none: judged again.
  if (tail && stored[n - 3] != 0.0 && std::isfinite(stored[n - 2]) && stored[n - 1] >= 0.0 &&
      stored[n - 1] <= 100.0) {
    counters_.structure_excess = stored[n - 2];
    counters_.structure_lag = static_cast<int>(stored[n - 1]);
  }
}

// ---- the robustness filter -----------------------------------------------------------------

void zero_phase_lowpass(Eigen::Ref<Eigen::VectorXd> u, double pole) noexcept {
  if (!(pole > 0.0 && pole < 1.0) || u.size() == 0) return;
  const Eigen::Index n = u.size();
  double s = u(0);
  for (Eigen::Index k = 0; k < n; ++k) u(k) = s = pole * s + (1.0 - pole) * u(k);
  s = u(n - 1);
  for (Eigen::Index k = n - 1; k >= 0; --k) u(k) = s = pole * s + (1.0 - pole) * u(k);
}

}  // namespace akfilc

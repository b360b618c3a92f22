#pragma once
// The within-trial correction (spec section 9): the one-step inverse on the parameter filter's
// live estimate, with theta^(k) from data up to y(k) and the planned input u_ff,
//
//     u(k) = u_ff(k) + g [r(k+1) - y^(k+1 | u_ff(k))] / b^_1,   |u(k) - u_ff(k)| <= c max|u_ff|
//
// off in trial 0 and for k < start_sample; the law then learns from the total applied input.
// Three parts, one job each:
//   WithinTrialCorrection  the loop side: O(1) per sample, noexcept, no allocation; its guard
//                          cuts the correction for the rest of a trial when the one-step
//                          residual leaves its expected variance, the correction sits at its
//                          clip (a loop that oscillates), or the error outgrows the recent
//                          trials' (cut_error x the largest of the last five)
//   CorrectionPlanner      the learner side: runs nothing until an uncorrected trial's data
//                          fit the model's structure (structure_check.hpp: a delay, lag or
//                          resonance the model lacks keeps the correction off for good); turns
//                          it off for good after a trial the loop side cut; halves the gain
//                          (below min_gain: off for good) when a corrected trial's error grew
//                          or crept up trial after trial (and, on the trial's model, the
//                          correction did not make it smaller: a plant that moved is no reason;
//                          a creep also caps the gain), lets it recover otherwise, judging
//                          y(start + 1..N); checks the trial-domain map (spec section 9)
//                          |Q(w)| rho/(rho + q|G(w)|^2) |F(w)| < map_limit on the planned
//                          model, choosing the gain and the zero-phase robustness filter Q
//   zero_phase_lowpass     the robustness filter on the whole next input (forward-backward)

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <akfilc/estimation/parameter_filter.hpp>
#include <akfilc/learning/diagnostics.hpp>
#include <akfilc/learning/solver.hpp>
#include <akfilc/lifted/arx_model.hpp>

namespace akfilc {

enum class WithinTrialMode : std::uint8_t { off, inverse };
WithinTrialMode parse_within_trial_mode(const std::string& s);  ///< throws std::invalid_argument
std::string to_string(WithinTrialMode m);

struct WithinTrialConfig {
  double gain = 0.6;  ///< g in (0, 1]
  double clip = 0.2;  ///< |u - u_ff| <= clip * max|u_ff|
  double filter_cutoff =
      0.0;                  ///< Hz of the robustness filter where the map check needs it (0: off)
  double map_limit = 0.98;  ///< the largest trial-domain map allowed at planning
  double residual_limit = 25.0;  ///< in-trial guard: smoothed nu^2 / S above this cuts
  double cut_error = 10.0;    ///< in-trial guard: |e(k)| above this x the recent 5 trials' max cuts
  double error_growth = 2.0;  ///< between trials: ||e|| above this x the recent median halves g
  double recovery = 1.25;     ///< between trials: g grows by this after a trial at or below the
                              ///< recent median
  double min_gain = 0.05;     ///< the guard turns the correction off below this gain
  double structure_limit = 0.3;  ///< the structure check's largest residual correlation excess
  int start_sample = 5;          ///< no correction for k < start_sample
  WithinTrialMode mode = WithinTrialMode::off;
};

/// What the learner plans for one trial's correction (gain 0: off).
struct CorrectionPlan {
  double gain = 0.0;
  double clip = 0.0;  ///< |du| <= clip * max |u_ff|
  int start_sample = 0;
  double residual_limit = std::numeric_limits<double>::infinity();
  double error_limit =
      std::numeric_limits<double>::infinity();  ///< in-trial guard on y(k > start) [m]
};

/// What the loop did with a trial's correction.
struct CorrectionReport {
  int active = 0;              ///< samples corrected
  int clipped = 0;             ///< of them, at the clip
  bool cut = false;            ///< the in-trial guard turned the correction off
  int cut_sample = -1;         ///< where
  double max_share = 0.0;      ///< max |du| / max |u_ff|
  double peak_residual = 0.0;  ///< the largest smoothed nu^2 / S
  double peak_clipping = 0.0;  ///< the largest smoothed fraction of samples at the clip
  /// Filled by the learner: ||e|| the trial would have had without the correction, on the
  /// trial's estimated model (e + G^_i du); NaN: not known, the guard counts every growth.
  double uncorrected_norm = std::numeric_limits<double>::quiet_NaN();
};

/// The loop side (one per axis). begin_trial at the trial's start, input(k) each sample after
/// the filter has taken y(k).
class WithinTrialCorrection {
 public:
  void begin_trial(const CorrectionPlan& plan, double max_abs_u_ff) noexcept;
  /// u(k) for the plant. e_now = r(k) - y(k); y_valid: y(k) was measured (else: u_ff).
  double input(int k, double u_ff, double r_next, double e_now, bool y_valid,
               const ParameterFilter& filter) noexcept;
  const CorrectionReport& report() const noexcept { return report_; }

 private:
  bool guard_trips(int k, double e_now, const ParameterFilter& filter) noexcept;

  CorrectionPlan plan_;
  double max_u_ff_ = 0.0;
  double residual_ewma_ = 0.0;
  double clip_ewma_ = 0.0;
  long last_updates_ = 0;
  CorrectionReport report_;
};

/// The guard's and the check's counters, for the trial report.
struct CorrectionCounters {
  int backoffs = 0;        ///< gain halved after a trial whose error grew, or off after a cut
  int cuts = 0;            ///< trials the in-trial guard cut
  int map_reductions = 0;  ///< trials planned with a gain below the guard's for the map check
  int filtered = 0;        ///< trials planned with the robustness filter
  bool disabled = false;   ///< the guard turned the correction off for good
  /// The structure check (NaN: not yet judged); above structure_limit it set disabled.
  double structure_excess = std::numeric_limits<double>::quiet_NaN();
  int structure_lag = 0;  ///< where the excess was largest
};

/// The learner side (one per axis, persistent across trials).
class CorrectionPlanner {
 public:
  CorrectionPlanner(WithinTrialConfig config, Weights weights, double period);

  /// After trial i (whose plan and report are given): the plan of trial i+1 on the model it is
  /// planned with, and the robustness filter applied to u_next where the map check needs it.
  const CorrectionPlan& plan_next(const ErrorStats& error, const CorrectionReport& report,
                                  const ArxModel& next, Eigen::VectorXd& u_next);
  const CorrectionPlan& plan() const { return plan_; }
  const CorrectionCounters& counters() const { return counters_; }
  double guard_gain() const { return gain_; }
  /// The largest |Q(w)| rho/(rho + q|G(w)|^2) |F(w)| over w in (0, pi] (filtered: with Q).
  double map_peak(const ArxModel& model, double gain, bool filtered) const;
  bool enabled() const { return cfg_.mode == WithinTrialMode::inverse; }
  /// True until an uncorrected, excited trial has been judged by the structure check (false
  /// once the correction is off for good: nothing to judge for).
  bool needs_structure_check() const {
    return enabled() && !counters_.disabled && std::isnan(counters_.structure_excess);
  }
  /// Judges one uncorrected trial (y(0..N), the applied u(0..N-1)) with the model's orders; the
  /// correction runs only after data that fit, and never after data that do not.
  void judge_structure(const Eigen::VectorXd& y, const Eigen::VectorXd& u,
                       const std::uint8_t* valid, int na, int nb);
  /// The first sample the correction acts on: the guard judges the error from y(start + 1) on.
  int start_sample() const { return cfg_.start_sample; }

  std::vector<double> export_state() const;
  void import_state(const std::vector<double>& s);  ///< throws std::invalid_argument

 private:
  void guard(const ErrorStats& error, const CorrectionReport& report);

  WithinTrialConfig cfg_;
  Weights weights_;
  double pole_;              ///< of the robustness filter's first-order section, exp(-2 pi fc Ts)
  double gain_;              ///< the guard's gain (the map check may plan less)
  double ceiling_;           ///< what it may recover to: half the gain of the last creep
  int creep_ = 0;            ///< corrected trials in a row whose error grew ...
  double creep_from_ = 0.0;  ///< ... from this norm
  double last_norm_ = std::numeric_limits<double>::infinity();
  std::vector<double> recent_norms_;  ///< of the last trials, for the growth test
  std::vector<double> recent_max_;    ///< the last trials' largest errors (none cut, from the
                                      ///< first corrected one on), for the in-trial error limit
  CorrectionPlan plan_;
  CorrectionCounters counters_;
};

/// Zero-phase low-pass, in place: the first-order section forward, then backward, each started
/// at its end value (no step at the trial's edges). pole in [0, 1); 0: unchanged. No allocation.
void zero_phase_lowpass(Eigen::Ref<Eigen::VectorXd> u, double pole) noexcept;

}  // namespace akfilc

#pragma once
// The offline experiment (spec section 8): each method runs the scenario's trials on the plant
// simulator, with the same noise in the same trial for every method.
//
//   pid        the PI(D) baseline, the same every trial (no learning)
//   norm-ilc   norm-optimal ILC with the fixed nominal model
//   akf-hold   AKF-ILC, predictor hold (the paper's method)
//   akf-trend  AKF-ILC, predictor trend
//   akf-auto   AKF-ILC, predictor auto (the product default)
//   akf-auto-wt  akf-auto with the within-trial correction `inverse` (spec section 9)
//   oracle     the same law handed the plant's true models of trials i and i+1 (a yardstick)
//   oracle-causal  the same with trial i+1's model as known after trial i: its wear, wander and
//              drift, but not its random-walk step (the yardstick of any predictor)

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <akfilc/estimation/predictor.hpp>
#include <akfilc/lifted/arx_model.hpp>
#include <akfilc/plant/plant.hpp>
#include <akfilc/simulation/scenario.hpp>

namespace akfilc {

enum class Method {
  pid,
  norm_ilc,
  akf_hold,
  akf_trend,
  akf_auto,
  akf_auto_wt,
  oracle,
  oracle_causal
};
Method parse_method(const std::string& name);  ///< throws std::invalid_argument
std::string to_string(Method m);
std::vector<Method> default_methods();  ///< the five of the paper's comparison

struct AxisTrialRecord {
  int trial = 0;
  int axis = 0;
  double mae = 0.0;       ///< mean |r - y| on the measured output, k = 1..N
  double mae_true = 0.0;  ///< mean |r - x| on the true position
  double rms = 0.0;
  double max_abs = 0.0;
  double contraction = 0.0;  ///< of the update after this trial (NaN: no learning)
  double rho = 0.0;          ///< the input-change weight of that update (NaN: no learning)
  bool monotonic = true;
  std::string predictor;
  std::array<double, Predictor::kCandidates> scores{};  ///< auto's scores [m] (NaN: none)
  int guarded = 0;                                      ///< model-guard fallbacks so far
  double a_hat = 0.0;  ///< first coefficients of the model the next input was planned with
  double b_hat = 0.0;
  double o_hat = 0.0;
  double a_true = 0.0;  ///< the plant of this trial
  double b_true = 0.0;
  double o_true = 0.0;
  double wt_gain = 0.0;  ///< the within-trial correction's gain in this trial (0: off)
  int wt_active = 0;     ///< samples it corrected
  int wt_backoffs = 0;   ///< its guard's interventions so far: gain halved, ...
  int wt_cuts = 0;       ///< ... in-trial cuts, ...
  int wt_filtered = 0;   ///< ... and trials planned with the robustness filter
  /// Its structure check's residual correlation excess (NaN: not judged yet, or no correction).
  double wt_structure = std::numeric_limits<double>::quiet_NaN();
  ArxModel next;              ///< every coefficient of the model the next input was planned with
  AxisTrialParameters plant;  ///< every coefficient of this trial's plant
};

/// One axis over the final trial, k = 0..N (u has N entries, k = 0..N-1).
struct AxisTrace {
  Eigen::VectorXd r, y, y_true, y_filtered, u;
};

struct MethodRun {
  Method method = Method::pid;
  std::vector<std::vector<AxisTrialRecord>> trials;  ///< [trial][axis]
  std::vector<AxisTrace> final_trace;                ///< [axis]
  bool diverged = false;
  int diverged_trial = -1;
  std::string diverged_reason;

  /// Mean MAE over trials [from, end) of one axis (NaN when none ran there).
  double steady_mae(int axis, int from) const;
};

using Progress = std::function<void(const MethodRun&, int trial)>;

MethodRun run_method(const Scenario& scenario, Method method, const Progress& progress = {});

}  // namespace akfilc

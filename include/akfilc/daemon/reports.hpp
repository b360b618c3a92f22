#pragma once
// What the daemon's learner reports after each trial, and the answers to operators' commands.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace akfilc::daemon {

/// One axis's results of one trial.
struct AxisReport {
  double rms = 0.0;               ///< of r - y over the valid samples [m]
  double max_error = 0.0;         ///< max |r - y| over the valid samples [m]
  std::vector<double> theta;      ///< end-of-trial parameter estimate (empty: not learned)
  std::vector<double> theta_std;  ///< its standard deviations
  double contraction = 0.0;       ///< of the law planned for the next trial
  double rho = 0.0;               ///< its input-change weight (learning_bandwidth.hpp)
  double solve_ms = 0.0;
  std::uint32_t bad_samples = 0;  ///< missing or rejected
  std::uint32_t saturations = 0;
  /// auto's scores per candidate (hold, offset, gain + offset, all, response), RMS [m];
  /// NaN: none
  std::vector<double> predictor_scores;
  int model_fallbacks = 0;  ///< model-guard fallbacks so far
  std::string model_guard;  ///< why this trial's model was replaced (empty: it was not)
  // The within-trial correction (spec section 9) in this trial, and its guard so far.
  double wt_gain = 0.0;      ///< its gain (0: off)
  int wt_active = 0;         ///< samples corrected
  bool wt_cut = false;       ///< the in-trial guard cut it
  int wt_backoffs = 0;       ///< guard interventions so far (gain halved, or off after a cut)
  int wt_filtered = 0;       ///< trials planned with the robustness filter so far
  bool wt_disabled = false;  ///< the guard has turned it off
  std::string wt_event;      ///< what the guard did after this trial (empty: nothing)
};

struct TrialReport {
  std::int64_t trial = 0;
  std::int64_t end_realtime_ns = 0;  ///< CLOCK_REALTIME when the trial's last sample was taken
  std::vector<AxisReport> axes;
  bool learned = true;
  std::vector<double> mae;  ///< per axis
  std::vector<std::string> predictor;
  double solve_ms = 0.0;
  std::uint64_t overruns = 0;  ///< during this trial
  std::uint64_t bad_samples = 0;
  std::uint64_t saturations = 0;
  bool state_saved = true;    ///< the state learned from this trial reached state_dir
  std::string persist_error;  ///< why not (empty when it did)
};

/// Where what was learned stands against the state file (the learner's view, for the slow side).
struct PersistStatus {
  std::uint64_t failures = 0;            ///< writes of the learned state that failed since start
  std::int64_t on_disk_next_trial = -1;  ///< the trial the file on disk resumes at; -1: none
  std::int64_t learned_next_trial = 0;   ///< the trial what was learned resumes at
  bool unsaved = false;                  ///< the latest learned state is not on disk
  bool holding = false;                  ///< trial.on_persist_failure: pause holds at home
  std::string last_error;                ///< the latest failure (empty once a write succeeds)

  bool operator==(const PersistStatus&) const = default;
};

/// One axis's traces of a completed trial (for CSV and DDS): r, y, y^ (k = 0..N), u (k < N).
struct TrialTrace {
  std::int64_t trial = -1;
  Eigen::VectorXd r, y, yf, u;
};

/// Test hooks, called on the loop thread when a trial starts and ends (null by default). They
/// let a test count allocations and locks exactly while a trial runs.
struct LoopHooks {
  void (*trial_started)() = nullptr;
  void (*trial_finished)() = nullptr;
};

/// The answer to an operator's command (DDS, akf-ilc-ctl): accepted, or rejected and why.
struct CommandResult {
  bool accepted = false;
  std::string reason;
};

}  // namespace akfilc::daemon

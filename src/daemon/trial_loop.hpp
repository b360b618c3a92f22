#pragma once
// The loop thread (SCHED_FIFO, mlockall): each tick, on an absolute schedule, read -> update ->
// write. It polls the drives' feedback, checks heartbeats, validates y(k) (missing, impossible
// jumps), steps each axis's filters (spec 5a, 5b), checks the following error, clamps u(k) and
// sends the commands and SYNC (u(k) = u_ff(k) plus the within-trial correction on the filter's
// live estimate, within_trial.hpp); between trials it waits at home for the learner's input.
// Everything is allocated before it starts: no tick allocates, locks, logs or blocks.

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "loop_phase.hpp"
#include "shared_state.hpp"
#include "trial_handoff.hpp"
#include <akfilc/can/bus.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/reports.hpp>
#include <akfilc/drive/can_master.hpp>
#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/learning/within_trial.hpp>

namespace akfilc::daemon {

class TrialLoop {
 public:
  TrialLoop(const DaemonConfig& config, can::Bus& bus,
            const std::vector<Eigen::VectorXd>& reference, TrialHandoff& handoff,
            SharedState& shared, LoopHooks hooks);

  /// Before the thread starts: the persisted filters of one axis, and the first trial.
  void restore(std::size_t axis, const FilterSnapshot& filters) noexcept;
  void set_first_trial(std::int64_t trial) noexcept { trial_ = trial; }
  /// The thread's body: until stopped, finished (when_done: exit) or stopped in Fault.
  void run() noexcept;

 private:
  void tick(std::int64_t now_ns, bool after_stall) noexcept;
  bool stop_tick() noexcept;
  bool check_faults() noexcept;
  void home_tick(std::int64_t now_ns) noexcept;
  void begin_reset_of_learning() noexcept;
  /// A trial's start and end are decided at home: false when the loop stays there this tick.
  bool leave_home(std::int64_t now_ns) noexcept;
  void report_late(std::int64_t now_ns) noexcept;
  void connecting_tick(std::int64_t now_ns) noexcept;
  void resetting_tick() noexcept;
  void recover_from_fault(std::int64_t now_ns) noexcept;
  void begin_trial() noexcept;
  void homing_tick(std::int64_t now_ns) noexcept;
  void running_tick() noexcept;
  bool take_sample(std::size_t axis, AxisSlot& slot) noexcept;
  void send_inputs(TrialSlot& slot) noexcept;
  void end_trial() noexcept;
  /// The trial in progress is not learned from: the filters go back to its start.
  void abandon_trial() noexcept;
  void enter_fault(FaultReason r, int axis, std::uint16_t code, double value,
                   const drive::SdoFailure& sdo = {}) noexcept;
  /// Enters a phase and publishes its lifecycle state if it changed (or `announce`).
  void enter(Phase p, bool announce = false) noexcept;
  void emit(const Event& e) noexcept { shared_.events.push(e); }
  void wait_at_home_from(std::int64_t now_ns) noexcept;
  /// From begin_trial (the home command) to end_trial: the trial hooks and the filter snapshot.
  bool in_trial() const noexcept { return phase_ == Phase::homing || phase_ == Phase::running; }

  const DaemonConfig& cfg_;
  drive::CanMaster master_;
  const std::vector<Eigen::VectorXd>& reference_;  // r(0..N) per axis
  TrialHandoff& handoff_;
  SharedState& shared_;
  LoopHooks hooks_;
  std::size_t n_axes_;
  int N_;
  std::vector<AxisEstimator> estimators_;
  std::vector<FilterSnapshot> trial_start_;         // the filters when the trial in progress began
  std::vector<WithinTrialCorrection> corrections_;  // per axis (spec section 9)

  Phase phase_ = Phase::connecting;
  Phase after_connecting_ = Phase::idle;  // where a (re)connection goes on
  bool running_ = true;
  TrialSlot* slot_ = nullptr;  // the trial in progress
  std::int64_t trial_ = 0;
  int k_ = 0;
  std::int64_t wait_since_ns_ = 0;
  std::int64_t home_sent_ns_ = 0;  // when the homing ended with the last command (monotonic)
  bool homed_ = false;             // this trial's homing is done: SYNC #0 next
  bool late_reported_ = false;
  std::uint64_t overruns_at_start_ = 0;
  std::array<double, drive::kMaxAxes> u_now_{};
  std::array<double, drive::kMaxAxes> y_prev_{};  // last valid y per axis
  std::array<int, drive::kMaxAxes> k_valid_{};    // its sample index
};

}  // namespace akfilc::daemon

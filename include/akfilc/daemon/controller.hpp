#pragma once
// The daemon's heart: the 100 Hz loop thread, the between-trial learning thread, the hand-off
// between them, the trial lifecycle and the safety checks (issue 4).
//
//   loop thread (SCHED_FIFO, mlockall)            learning thread (ordinary)
//   ----------------------------------            --------------------------
//   each tick, on an absolute schedule:           waits for a completed trial;
//     poll feedback (TPDO1), check heartbeats     runs the predictor and the ILC update
//     validate y(k) (missing, impossible jumps)   (Riccati), the diagnostics;
//     AxisEstimator::step per axis (5a, 5b)       writes u_{i+1} and the prior into the
//     following-error check, clamp u(k)           other slot and hands it to the loop;
//     send RPDO1 commands, SYNC                   persists the learned state; logs the trial
//     record y, u, y^ into the trial's slot
//
// The hand-off is two TrialSlots whose ownership moves by an atomic flag (release/acquire) and a
// semaphore post: the loop fills slot i%2 during trial i and gives it to the learner at the
// end; the learner writes trial i+1's input into slot (i+1)%2, which it owns while the loop
// waits at home, and gives that slot to the loop. Neither side ever waits for the other inside a
// tick; the loop only checks the flag. Everything the loop touches is allocated before it
// starts: the loop never allocates, locks a mutex, logs or blocks (tests count it). Its events
// (state changes, faults) go through a lock-free ring to the main thread, which logs them.
//
// Lifecycle: Init -> Connecting (NMT, drives to Operation enabled) -> Idle -> Homing ->
// Running(i) -> Learning -> Homing -> ... -> Finished, and Fault from anywhere (quick stop,
// disable, the trial is not learned from; the learned state stays as persisted). From Fault, an
// operator's reset-fault (once the cause is gone) goes back to Connecting: the drives' faults are
// reset, they are brought up again, and the interrupted trial runs again from its start.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <semaphore>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include <akfilc/can/bus.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/drive/can_master.hpp>
#include <akfilc/estimation/axis_estimator.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/persistence/state_file.hpp>
#include <akfilc/runtime/loop_stats.hpp>
#include <akfilc/runtime/realtime.hpp>
#include <akfilc/runtime/spsc_ring.hpp>

namespace akfilc::daemon {

enum class Lifecycle : std::uint8_t {
  init,
  connecting,
  idle,
  homing,
  running,
  learning,
  finished,
  fault,
  stopped,
  paused,  ///< at home, drives enabled: a pause command holds the next trial until resume
};
const char* to_string(Lifecycle s) noexcept;

enum class FaultReason : std::uint8_t {
  none,
  bring_up_failed,
  following_error,
  drive_fault,
  emcy,
  heartbeat_lost,
  bus_off,
  boot_up,
  divergence,
  error_passive,
};
const char* to_string(FaultReason r) noexcept;

/// What the loop tells the slow side, through the event ring.
struct Event {
  enum class Type : std::uint8_t {
    state,
    fault,
    realtime,
    learning_late,
    trial_rejected,
    learning_reset,
    fault_cleared,  ///< reset by command: `reason` is the fault that was cleared
  } type = Type::state;
  Lifecycle state = Lifecycle::init;
  FaultReason reason = FaultReason::none;
  std::int32_t trial = -1;
  std::int32_t axis = -1;
  std::uint16_t code = 0;  ///< EMCY error code
  double value =
      0.0;  ///< the following error [m], the heartbeat's silence [s], the bad-sample fraction
  runtime::RealtimeResult rt{};
};

/// One trial's results, as the learning thread reports them (and the daemon prints).
struct AxisReport {
  double rms = 0.0;               ///< of r - y over the valid samples [m]
  double max_error = 0.0;         ///< max |r - y| over the valid samples [m]
  std::vector<double> theta;      ///< end-of-trial parameter estimate (empty: not learned)
  std::vector<double> theta_std;  ///< its standard deviations
  double contraction = 0.0;       ///< of the law planned for the next trial
  double solve_ms = 0.0;
  std::uint32_t bad_samples = 0;  ///< missing or rejected
  std::uint32_t saturations = 0;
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

class Controller {
 public:
  /// `restored`: the persisted state to resume from (its next_trial and inputs), or nullptr.
  Controller(const DaemonConfig& config, can::Bus& bus, const persistence::LearningState* restored,
             LoopHooks hooks = {});
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  void start();
  /// Finish the sample, quick-stop and disable the drives; the learner finishes persisting.
  void request_stop() noexcept { stop_requested_.store(true, std::memory_order_release); }

  // Operators' commands (from any thread but the loop's; they only set atomics the loop reads at
  // home between trials, so none of them can disturb a trial in progress).
  /// Run n more trials from the next one; only at home (Idle, Finished, Paused).
  CommandResult request_start(std::int64_t n);
  /// Hold at home after the trial in progress (or at once, between trials).
  CommandResult request_pause();
  CommandResult request_resume();
  /// Forget what was learned: back to the nominal models and u_0 = 0 at trial 0, the old state
  /// file kept aside; only at home. Afterwards the daemon waits (Idle) for a start command.
  CommandResult request_reset_learning();
  /// In Fault: clear it and bring the drives up again, then go on with the plan from the trial
  /// that was interrupted (it runs again from its start; a pause given before holds at home).
  /// Refused while the cause is still there (the bus bus-off or error-passive) and after a
  /// divergence (the learner has stopped: restart the daemon).
  CommandResult request_reset_fault();
  /// The trial before which the run ends (-1: until stopped).
  std::int64_t trials_planned() const noexcept {
    return trial_limit_.load(std::memory_order_acquire);
  }
  bool pause_requested() const noexcept { return pause_.load(std::memory_order_acquire); }
  /// Joins both threads (after Finished, Fault or a stop).
  void join();

  Lifecycle state() const noexcept { return state_.load(std::memory_order_acquire); }
  bool done() const noexcept;  ///< Finished, Fault or Stopped, and the loop has ended
  FaultReason fault_reason() const noexcept {
    return fault_reason_.load(std::memory_order_acquire);
  }
  std::int64_t next_trial() const noexcept { return next_trial_.load(std::memory_order_acquire); }
  const runtime::LoopStats& stats() const noexcept { return stats_; }
  std::uint64_t cycles() const noexcept { return stats_.cycles.load(std::memory_order_relaxed); }

  bool pop_event(Event& e) noexcept { return events_.pop(e); }
  bool pop_report(TrialReport& r);
  /// A state write that failed (the run goes on; the message names the path).
  bool pop_persist_error(std::string& e);
  /// Traces of the last completed trial (for CSV): [axis] r, y, y^, u.
  struct Trace {
    std::int64_t trial = -1;
    Eigen::VectorXd r, y, yf, u;
  };
  std::vector<Trace> last_traces() const;
  /// The learned state as persisted last (or to persist now).
  persistence::LearningState learned_state() const;
  std::uint64_t config_hash() const noexcept { return hash_; }

 private:
  struct AxisSlot {
    Eigen::VectorXd input;                   // u_i, from the learner (N)
    std::array<double, kMaxParams> prior{};  // theta of the prior model
    Eigen::VectorXd applied;                 // the clamped u actually sent (N)
    Eigen::VectorXd y;                       // measured, k = 0..N
    Eigen::VectorXd yf;                      // filtered, k = 0..N
    std::vector<std::uint8_t> valid;         // k = 0..N
    std::vector<double> filter_end;          // raw parameter-filter state at the end of the trial
    double qx = 0.0;
    double rx = 0.0;
    long updates = 0;
    std::uint32_t bad = 0;
    std::uint32_t saturated = 0;
  };
  struct TrialSlot {
    std::atomic<int> owner{0};  // 0: learner, 1: loop
    std::int64_t trial = 0;
    bool learnable = true;
    bool reset = false;  // handed to the learner to reset learning, not to learn
    std::int64_t end_realtime_ns = 0;
    std::uint64_t overruns = 0;
    std::vector<AxisSlot> axes;
  };
  enum class Phase : std::uint8_t {
    connecting,
    wait_input,
    homing,
    running,
    resetting,
    fault,
    stopping
  };

  void loop_main();
  void learner_main(std::int64_t first_trial);
  void tick(std::int64_t now_ns, bool after_stall);
  void begin_trial();
  void homing_tick(std::int64_t now_ns);
  void running_tick(double now_s);
  /// From begin_trial (the home command) to end_trial: the trial hooks and the filter snapshot.
  bool in_trial() const { return phase_ == Phase::homing || phase_ == Phase::running; }
  void end_trial();
  bool at_home_waiting(std::int64_t now_ns);
  void reset_learning_on_learner(TrialSlot& handed, std::int64_t& trial,
                                 std::vector<std::vector<double>>& filter_good,
                                 std::vector<std::array<double, 2>>& sf_good);
  void enter_fault(FaultReason r, int axis, std::uint16_t code, double value);
  void connecting_tick(std::int64_t now_ns);
  void recover_from_fault(std::int64_t now_ns);
  void set_state(Lifecycle s, std::int64_t trial) noexcept;
  persistence::LearningState learned_state_for(std::int64_t next_trial) const;

  DaemonConfig cfg_;
  can::Bus& bus_;
  drive::CanMaster master_;
  LoopHooks hooks_;
  std::uint64_t hash_;
  std::size_t n_axes_;
  int N_;
  std::vector<AxisEstimator> estimators_;      // loop thread only
  std::vector<std::vector<double>> snapshot_;  // filter state at trial start (loop thread)
  std::vector<AxisLearner> learners_;          // learning thread only
  std::vector<Eigen::VectorXd> reference_;     // r(0..N) per axis
  std::array<TrialSlot, 2> slots_;
  std::counting_semaphore<4> handed_{0};

  // loop-thread state
  Phase phase_ = Phase::connecting;
  Phase after_connecting_ = Phase::wait_input;  // where a (re)connection goes on
  std::int64_t trial_ = 0;
  int k_ = 0;
  std::int64_t wait_since_ns_ = 0;
  std::int64_t home_sent_ns_ = 0;  ///< when begin_trial sent the home command (monotonic)
  bool late_reported_ = false;
  std::uint64_t overruns_at_start_ = 0;
  std::array<double, drive::kMaxAxes> u_now_{};
  std::array<double, drive::kMaxAxes> y_prev_{};  // last valid y per axis
  std::array<int, drive::kMaxAxes> k_valid_{};    // its sample index

  std::atomic<Lifecycle> state_{Lifecycle::init};
  std::atomic<FaultReason> fault_reason_{FaultReason::none};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> loop_done_{false};
  std::atomic<bool> learner_fault_{false};
  std::atomic<std::int64_t> next_trial_{0};
  // commands (slow side -> loop)
  std::atomic<std::int64_t> trial_limit_{-1};
  std::atomic<std::int64_t> start_request_{0};  // n more trials, applied by the loop at home
  std::atomic<bool> pause_{false};
  std::atomic<bool> hold_{false};  // wait for a start command (after a reset of learning)
  std::atomic<bool> reset_requested_{false};
  std::atomic<bool> reset_done_{false};
  std::atomic<bool> fault_reset_requested_{false};
  runtime::LoopStats stats_;
  runtime::SpscRing<Event, 256> events_;

  // learning thread -> main: reports and the persisted state (guarded by a mutex: slow side only)
  mutable std::mutex slow_mutex_;
  std::vector<TrialReport> reports_;
  std::vector<std::string> persist_errors_;
  persistence::LearningState persisted_;
  std::vector<Trace> traces_;

  std::thread loop_thread_;
  std::thread learner_thread_;
};

}  // namespace akfilc::daemon

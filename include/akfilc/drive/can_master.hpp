#pragma once
// The CANopen master side of the drive protocol: what the controller runs against the axis
// drives (the simulated ones of akf-ilc-drive-sim, or real CiA 402 drives with the mapping of
// docs/can-protocol.md). It brings the nodes up (commissioning by SDO: identity, PDO mapping,
// cycle period, heartbeat, mode; then NMT start, CiA 402 to Operation enabled), homes
// them, and per loop tick takes the feedback that has arrived (TPDO1), sends the drive commands
// (RPDO1) and SYNC, watches heartbeats (consumer) and EMCY, and stops the drives safely (quick
// stop, disable).
//
// The per-tick calls (poll, send_commands, send_sync, check_heartbeats) use only fixed-size
// storage: no allocation, no locks, no blocking (the bus is polled with a zero timeout), so the
// real-time loop can call them. bring_up() and the other set-up calls may wait.

#include <array>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <akfilc/can/bus.hpp>
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/cia402.hpp>
#include <akfilc/drive/commissioning.hpp>
#include <akfilc/drive/homing.hpp>
#include <akfilc/drive/sdo_client.hpp>
#include <akfilc/drive/sdo_failure.hpp>

namespace akfilc::drive {

inline constexpr std::size_t kMaxAxes = 8;

// The homing handshake of the drive-command mode -1 (docs/can-protocol.md, "Homing and SYNC
// #0"): controlword bit 4 is operation-mode specific in CiA 402; here its rising edge homes the
// axis for the next trial.
/// Rising edge: home, next trial (the bit homing mode's start uses).
inline constexpr std::uint16_t kControlwordHome = can::cia402::cw::kHomingStart;
/// The axis is homed for a trial (the bit homing mode's "attained" uses).
inline constexpr std::uint16_t kStatuswordHomed = can::cia402::sw::kHomingAttained;

/// Seconds on the steady clock: the time base of every `now` here.
double monotonic_seconds() noexcept;

struct MasterAxisConfig {
  std::string name = "X";
  unsigned node = 1;
  double position_step = 1e-6;  ///< metres per encoder count
  double command_step = 1e-5;   ///< drive-command units per count
  ExpectedIdentity identity;    ///< checked against 0x1018 at bring-up
  std::vector<SdoWrite> sdo;    ///< drive-specific writes at bring-up, each read back
  std::int8_t mode = can::canopen::kModeDriveCommand;  ///< 0x6060: what RPDO1's command is
  /// The trials' lowest and highest position [counts], checked against 0x607D; none: unchecked.
  std::optional<std::array<std::int32_t, 2>> travel{};
  HomingConfig homing{};  ///< before each trial: the edge, or CiA 402 homing by method
};

struct MasterConfig {
  std::vector<MasterAxisConfig> axes;
  double heartbeat_timeout = 0.25;  ///< s without a heartbeat before the node counts as lost
  double period = 0.01;             ///< the SYNC period written to 0x1006 and 0x60C2 [s]
  double heartbeat_producer = 0.1;  ///< written to each node's 0x1017 [s]
  SdoTiming sdo;                    ///< per SDO transfer at bring-up
};

/// The latest TPDO1 of one axis.
struct AxisFeedback {
  bool fresh = false;       ///< arrived since the last take_feedback()
  std::int32_t counts = 0;  ///< position actual value
  double position = 0.0;    ///< counts * position_step [m]
  std::uint16_t statusword = 0;
  std::uint64_t received = 0;  ///< TPDO1 frames so far
};

enum class MasterFault : std::uint8_t {
  none,
  heartbeat_lost,
  emcy,
  drive_fault,
  bus_off,
  error_passive,  ///< the controller's error counters passed 127: the bus is failing
  boot_up,
  commissioning,   ///< an SDO of the bring-up failed or read back a wrong value (FaultReport::sdo)
  homing_error,    ///< the drive reported homing error (statusword bit 13, in emcy_code)
  homing_timeout,  ///< homing not attained in time (FaultReport::sdo: a mode switch in progress)
  homing_mode,     ///< the switch to homing mode or back failed (FaultReport::sdo says why)
};
std::string_view to_string(MasterFault f) noexcept;

/// Why the master stopped: which fault, which axis, and the EMCY error code if any.
struct FaultReport {
  MasterFault fault = MasterFault::none;
  int axis = -1;
  std::uint16_t emcy_code = 0;  ///< the EMCY error code; homing_error: the statusword
  std::uint8_t emcy_register = 0;
  double silence = 0.0;  ///< heartbeat_lost: s since the node's last heartbeat, when judged
  SdoFailure sdo;        ///< commissioning: which object and why
};

class CanMaster {
 public:
  CanMaster(can::Bus& bus, MasterConfig config);

  std::size_t axes() const { return axes_count_; }
  const MasterAxisConfig& axis_config(std::size_t axis) const { return config_.axes[axis]; }

  // ---- set-up ----
  /// Commission every node by SDO (commissioning.hpp), NMT start, then drive every axis to
  /// Operation enabled, pumping SYNC every `period` s until
  /// all report it or `timeout` s pass. Returns false on timeout or fault (see fault()). Waits:
  /// for tools and tests; the loop uses begin_bring_up() and bring_up_step() instead.
  bool bring_up(double period, double timeout);

  enum class BringUp : std::uint8_t { pending, done, failed };
  /// The same bring-up one step per loop tick, never waiting (real-time safe): begin, then after
  /// each poll() call bring_up_step() until it is done (every axis in Operation enabled) or failed
  /// (a fault, see fault(), or `timeout` s passed).
  void begin_bring_up(double now, double timeout) noexcept;
  BringUp bring_up_step(double now) noexcept;
  /// While commissioning: waits at most `budget` for the nodes' SDO answers and handles every
  /// frame that arrives, so that one loop tick runs many SDO exchanges instead of one (the
  /// loop owns the bus; nothing else waits on it). Returns at once outside commissioning.
  void await_commissioning(double now, std::chrono::nanoseconds budget) noexcept;
  /// True while a node's commissioning has not finished (the bring-up's first part).
  bool commissioning_pending() const noexcept;
  /// After a fault: forget it and the drives' last feedback, and begin a new bring-up (which
  /// resets drive faults with the controlword's fault-reset edge and NMT-starts a node that
  /// rebooted). The caller makes sure that the cause is gone (e.g. the bus is no longer bus-off).
  void recover(double now, double timeout) noexcept;
  /// Homes every axis before a trial (homing.hpp): begin, then homing_step() once per tick
  /// after poll() until done (the next SYNC reports y(0)) or failed (see fault()). Axes homed by
  /// method first; the edge axes get their edge in the step that returns done. Real-time safe.
  enum class Homing : std::uint8_t { pending, done, failed };
  void begin_homing(double now) noexcept;
  Homing homing_step(double now) noexcept;
  /// begin_homing and homing_step until done or failed, pumping ticks every `period` s: for
  /// tools and tests, like bring_up().
  bool home(double now, double period = 0.0);

  // ---- per tick (real-time safe) ----
  /// Reads everything that has arrived, without waiting. `now`: seconds, steady clock.
  void poll(double now) noexcept;
  /// Sends RPDO1 (controlword + drive command) per axis; u in drive-command units. Commands
  /// beyond the int32 range are clamped (and counted).
  void send_commands(const double* u) noexcept;
  /// SYNC with the CiA 301 counter (1..240, cyclic); only TPDO1 echoing it is fresh feedback.
  void send_sync() noexcept;
  /// Heartbeat consumer: faults a node whose heartbeat is older than the timeout.
  /// `after_stall`: the caller itself did not run on time before this call (its tick came late).
  /// A timeout found then is judged once more at the next call instead, since what arrived
  /// during the stall may not have been delivered yet: the loop, at the highest priority, runs
  /// before the kernel's CAN receive path (an IRQ thread under PREEMPT_RT) and before a drive
  /// simulator on the same machine catch up. One call of grace per stall, never two in a row:
  /// a loop that is late at every tick is judged at every other one.
  void check_heartbeats(double now, bool after_stall = false) noexcept;
  const AxisFeedback& feedback(std::size_t axis) const noexcept { return feedback_[axis]; }
  /// Clears the fresh flags (call once the tick has used the feedback).
  void take_feedback() noexcept;
  bool all_fresh() const noexcept;

  // ---- stopping ----
  void quick_stop() noexcept;
  void disable() noexcept;
  void fault_reset() noexcept;

  const FaultReport& fault() const noexcept { return fault_; }
  bool faulted() const noexcept { return fault_.fault != MasterFault::none; }
  void clear_fault() noexcept { fault_ = {}; }
  std::uint64_t rejected_frames() const noexcept { return decoder_.rejected_total(); }
  std::uint64_t clamped_commands() const noexcept { return clamped_; }
  /// TPDO1 frames that answered an earlier SYNC than the last one sent (late), discarded.
  std::uint64_t late_replies() const noexcept { return late_; }
  double last_heartbeat(std::size_t axis) const noexcept { return last_heartbeat_[axis]; }
  /// The commissioning of an axis at the last bring-up (its identity once done).
  const Commissioning& commissioning(std::size_t axis) const noexcept { return commission_[axis]; }

 private:
  void raise(MasterFault f, int axis, std::uint16_t code = 0, std::uint8_t reg = 0) noexcept;
  /// One received frame: what poll() does with each.
  void handle(const can::Frame& frame, double now) noexcept;
  void on_sdo(const can::canopen::Sdo& s, double now) noexcept;
  /// Drives the commissioning of every axis; true once all are done.
  bool commission_step(double now) noexcept;
  void send_if(const std::optional<can::Frame>& f) noexcept {
    if (f) (void)bus_.send(*f);
  }
  int axis_of(unsigned node) const noexcept;
  void raise_homing(std::size_t axis) noexcept;

  can::Bus& bus_;
  MasterConfig config_;
  std::size_t axes_count_;
  std::array<can::cia402::DriveMaster, kMaxAxes> drive_{};
  std::array<std::uint16_t, kMaxAxes> controlword_{};
  std::array<AxisFeedback, kMaxAxes> feedback_{};
  std::array<double, kMaxAxes> last_heartbeat_{};
  std::array<bool, kMaxAxes> heartbeat_seen_{};
  std::array<Commissioning, kMaxAxes> commission_{};
  std::array<AxisHoming, kMaxAxes> homing_{};
  bool homing_active_ = false;
  bool heartbeat_deferred_ = false;  ///< the last check found a timeout and gave it grace
  can::canopen::Decoder decoder_;
  FaultReport fault_;
  std::uint64_t clamped_ = 0;
  std::uint64_t late_ = 0;
  std::uint8_t sync_counter_ = 0;  // of the last SYNC sent, 1..240
  bool running_ = false;           // after bring_up: drive faults and boot-ups are faults
  double bring_up_start_ = 0.0;
  double bring_up_timeout_ = 0.0;
  double last_nmt_ = -1.0;
};

}  // namespace akfilc::drive

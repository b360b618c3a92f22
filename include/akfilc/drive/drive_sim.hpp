#pragma once
// The simulated drive node (what akf-ilc-drive-sim runs): one CANopen CiA 301/402 node per axis,
// each driving the plant simulator of the core (spec section 2), so that a trial over the bus is
// bit for bit the offline trial with the same seed and inputs.
//
// Per node:
//   - NMT: boot-up heartbeat, pre-operational; start / stop / pre-operational / reset node /
//     reset communication. PDOs only while operational.
//   - CiA 402 power state machine driven by RPDO1's controlword; the drive command (0x2000) is
//     applied only in Operation enabled.
//   - Homing: a rising edge of controlword bit 4 (operation-mode specific in CiA 402; in the
//     drive-command mode -1 it means "home") homes the axis to x0 and starts the next trial of
//     the plant (trial first_trial, first_trial + 1, ...). Statusword bit 12 reads "homed".
//   - Per SYNC: apply the drive command received since the previous SYNC for one sample of the
//     plant (the first SYNC after homing applies none and reports y(0)), sample the position,
//     send TPDO1. So SYNC #k of a trial reports y(k): the trial is the lifted system of the spec.
//   - Heartbeat producer at the configured period.
// Fault injection: drop a fraction of the frames it sends, delay TPDO1 by whole SYNC periods,
// stop the heartbeat after a time, raise an EMCY (and Fault) at a given trial and sample, send
// glitched positions (an INT32 extreme or any value, or an impossible jump from the true position),
// lose every node's samples for a burst of SYNCs, go silent after a time.

#include <atomic>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include <akfilc/can/bus.hpp>
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/cia402.hpp>
#include <akfilc/plant/plant.hpp>

namespace akfilc::drive {

inline constexpr std::uint16_t kControlwordHome = 1U << 4;   ///< rising edge: home, next trial
inline constexpr std::uint16_t kStatuswordHomed = 1U << 12;  ///< the axis is homed for a trial

struct DriveAxisConfig {
  std::string name = "X";
  unsigned node = 1;
  int plant_index = 0;          ///< the axis's index in the scenario (its noise stream)
  double position_step = 1e-6;  ///< metres per encoder count (0x6064)
  double command_step = 1e-5;   ///< drive-command units per count (0x2000)
  AxisPlantConfig plant;
};

struct DriveFaults {
  double drop_fraction = 0.0;         ///< of the frames the drives send
  int delay_syncs = 0;                ///< TPDO1 sent this many SYNCs late
  double heartbeat_stop_after = 0.0;  ///< s after start; 0: never
  int emcy_trial = -1;                ///< trial in which to raise an EMCY; -1: never
  int emcy_sample = 100;
  unsigned emcy_node = 0;            ///< 0: the first axis
  std::uint16_t emcy_code = 0x7305;  ///< incremental sensor 1 fault
  int glitch_trial = -1;             ///< trial with a glitched position; -1: never
  int glitch_sample = 50;
  unsigned glitch_node = 0;  ///< 0: the first axis
  std::int32_t glitch_value = 2147483647;
  double silent_after = 0.0;  ///< s after start: send nothing more; 0: never
  /// More glitched positions (akf-ilc-drive-sim --glitch, --glitch-jump), besides the one above.
  struct Glitch {
    int trial = 0;
    int sample = 0;
    unsigned node = 0;  ///< 0: the first axis
    /// false: send `value` counts instead of the position; true: send the position plus
    /// `value` counts (saturated to INT32), an impossible jump that is no encoder extreme.
    bool jump = false;
    std::int32_t value = 0;
  };
  std::vector<Glitch> glitches;
  /// Bursts of lost samples (--lose): no node sends TPDO1 for `count` SYNCs from y(sample) of
  /// `trial` on (as when the bus or the drives stall), counted in frames_dropped.
  struct Loss {
    int trial = 0;
    int sample = 0;
    int count = 1;
  };
  std::vector<Loss> losses;
};

struct DriveSimConfig {
  std::vector<DriveAxisConfig> axes;
  std::uint64_t seed = 1;
  double heartbeat_period = 0.1;  ///< s
  int first_trial = 0;
  DriveFaults faults;
};

struct DriveSimStats {
  std::uint64_t syncs = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;  ///< by the drop fault
  std::uint64_t rejected = 0;        ///< received frames that did not decode
  std::uint64_t homings = 0;
};

class DriveSimulator {
 public:
  explicit DriveSimulator(DriveSimConfig config);

  /// Boot: every node sends its boot-up heartbeat and enters pre-operational.
  void boot(can::Bus& bus, double now);
  /// A received frame (at time now, seconds on any monotonic clock).
  void on_frame(const can::Frame& frame, can::Bus& bus, double now);
  /// Time-driven work (heartbeats); call at next_deadline() at the latest.
  void on_time(can::Bus& bus, double now);
  double next_deadline() const { return next_heartbeat_; }

  /// Runs until `stop` is set: poll on the bus descriptor, frames and heartbeats.
  void run(can::Bus& bus, const std::atomic<bool>& stop);

  const DriveSimStats& stats() const { return stats_; }
  /// Trial the node is in (-1 before its first homing).
  int trial(std::size_t axis) const { return nodes_[axis].trial; }
  can::cia402::State state(std::size_t axis) const { return nodes_[axis].sm.state(); }
  can::canopen::NmtState nmt(std::size_t axis) const { return nodes_[axis].nmt; }

 private:
  struct Node {
    Node(const DriveAxisConfig& c, std::uint64_t seed)
        : cfg(c), plant(c.plant, seed, c.plant_index) {}
    DriveAxisConfig cfg;
    AxisPlant plant;
    can::cia402::DriveStateMachine sm;
    can::canopen::NmtState nmt = can::canopen::NmtState::boot_up;
    std::uint16_t controlword = 0;
    std::int32_t command = 0;
    int trial = -1;
    int sample = 0;           ///< k of the last reported y(k)
    bool y0_pending = false;  ///< homed, y(0) not yet reported
    bool homed = false;
    std::int32_t position = 0;
    bool emcy_sent = false;
    std::deque<can::Frame> delayed;
  };

  void send(can::Bus& bus, const can::Frame& frame, double now);
  void on_sync(can::Bus& bus, double now, std::uint8_t counter);
  void reboot(Node& n, can::Bus& bus, double now);
  std::int32_t to_counts(const Node& n, double metres) const;

  DriveSimConfig cfg_;
  std::vector<Node> nodes_;
  double start_ = -1.0;
  double next_heartbeat_ = 0.0;
  std::mt19937_64 drop_rng_;
  DriveSimStats stats_;
};

/// The drive simulator's configuration file (config/drive-sim.yaml): the bus interface, the
/// scenario whose plants the axes emulate, node ids, scales, heartbeat, faults. Throws
/// ConfigError naming the file, line and key.
struct DriveSimFile {
  std::string interface = "vcan0";
  DriveSimConfig config;
};
DriveSimFile load_drive_sim_config(const std::string& path);

}  // namespace akfilc::drive

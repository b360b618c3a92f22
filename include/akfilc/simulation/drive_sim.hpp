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
//     cyclic modes here it means "home") homes the axis to x0 and starts the next trial of
//     the plant (trial first_trial, first_trial + 1, ...). Statusword bit 12 reads "homed".
//     In homing mode 6 the edge starts the method of 0x6098: 35 and 37 (current position) home
//     at once; 17-30 (a limit or home switch, here at x0) move there at 0x6099:01 per SYNC
//     period first. Bits 12 (attained), 13 (error) and 10 (target reached) report it; the plant
//     does not step in mode 6.
//   - Per SYNC: apply the drive command received since the previous SYNC for one sample of the
//     plant (the first SYNC after homing applies none and reports y(0)), sample the position,
//     send TPDO1. So SYNC #k of a trial reports y(k): the trial is the lifted system of the spec.
//   - Heartbeat producer at the configured period, or at what the master wrote to 0x1017.
//   - SDO server over the node's object dictionary (drive_sim_od.hpp): identity 0x1018, PDO
//     communication and mapping parameters (the PDOs go out only while valid and mapped as the
//     codec's layout), 0x1006, 0x1017, 0x6060/0x6061, 0x60C2; the drive command is applied only
//     in modes of operation -1.
// Fault injection: drop a fraction of the frames it sends, delay TPDO1 by whole SYNC periods,
// stop the heartbeat after a time, raise an EMCY (and Fault) at a given trial and sample, send
// glitched positions (an INT32 extreme or any value, or an impossible jump from the true position),
// lose every node's samples for a burst of SYNCs, go silent after a time, SDO faults (no answer,
// an abort, a wrong value read back) per object.

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <akfilc/can/bus.hpp>
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/cia402.hpp>
#include <akfilc/drive/can_master.hpp>
#include <akfilc/plant/plant.hpp>
#include <akfilc/simulation/drive_sim_config.hpp>
#include <akfilc/simulation/drive_sim_od.hpp>

namespace akfilc::drive {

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
  double next_deadline() const;

  /// Runs until `stop` is set: poll on the bus descriptor, frames and heartbeats; `each`, if
  /// given, before every wait (e.g. to follow another thread's CPU).
  void run(can::Bus& bus, const std::atomic<bool>& stop, const std::function<void()>& each = {});

  const DriveSimStats& stats() const { return stats_; }
  /// Trial the node is in (-1 before its first homing).
  int trial(std::size_t axis) const { return nodes_[axis].trial; }
  can::cia402::State state(std::size_t axis) const { return nodes_[axis].sm.state(); }
  can::canopen::NmtState nmt(std::size_t axis) const { return nodes_[axis].nmt; }
  /// The node's object dictionary as it stands (what the master configured).
  const ObjectDictionary& dictionary(std::size_t axis) const { return nodes_[axis].od; }

 private:
  struct Node {
    Node(const DriveAxisConfig& c, std::uint64_t seed, const DriveSimConfig& all)
        : cfg(c), plant(c.plant, seed, c.plant_index), sdo(c.node, all.faults.sdo) {}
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
    /// Homing mode 6: the move in progress, and how the last homing ended.
    bool homing_moving = false;
    bool homing_attained = false;
    bool homing_error = false;
    std::int32_t position = 0;
    bool emcy_sent = false;
    std::deque<can::Frame> delayed;
    ObjectDictionary od;
    SdoServer sdo;
    double next_heartbeat = 0.0;
  };

  void send(can::Bus& bus, const can::Frame& frame, double now);
  void on_sync(can::Bus& bus, double now, std::uint8_t counter);
  void reboot(Node& n, can::Bus& bus, double now);
  void on_nmt(const can::canopen::Nmt& nmt, can::Bus& bus, double now);
  void on_rpdo(const can::canopen::Rpdo1& pdo);
  /// Home to x0 and start the plant's next trial (the edge, or a homing method's end).
  void home(Node& n);
  /// Homing mode: the controlword's start edge, and one SYNC period of the homing move.
  void start_homing(Node& n);
  void step_homing(Node& n);
  std::uint16_t statusword(const Node& n) const;
  void on_sdo(const can::canopen::Sdo& sdo, can::Bus& bus, double now);
  void send_tpdo(Node& n, can::Bus& bus, double now, std::int32_t reported, std::uint8_t counter);
  double heartbeat_period(const Node& n) const;
  double plant_input(const Node& n) const;
  std::int32_t to_counts(const Node& n, double metres) const;

  DriveSimConfig cfg_;
  std::vector<Node> nodes_;
  double start_ = -1.0;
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

namespace akfilc {
class YamlMap;
}

namespace akfilc::drive {

/// The `identity` map (vendor_id, product_code, revision, serial_base) and the `sdo` list of a
/// faults map ({kind: no_answer | abort | wrong_value, node, index, subindex, value}), shared by
/// config/drive-sim.yaml and the daemon's simulated bus.
DriveIdentity read_identity(YamlMap& m);
std::vector<DriveFaults::Sdo> read_sdo_faults(YamlMap& faults);
/// The `homing` map of a faults map ({kind: error | stall, node, trial}).
DriveFaults::Homing read_homing_fault(YamlMap& faults);

}  // namespace akfilc::drive

#pragma once
// What a simulated drive node emulates (include/akfilc/simulation/drive_sim.hpp): the plants of
// the axes with their node ids and scales, the seed, the heartbeat and the injected faults. Plain
// data, apart from the simulator, so that the daemon's configuration can hold its simulated bus
// without depending on the simulator or the scenario loader.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <akfilc/plant/plant.hpp>

namespace akfilc::drive {

struct DriveAxisConfig {
  std::string name = "X";
  unsigned node = 1;
  int plant_index = 0;          ///< the axis's index in the scenario (its noise stream)
  double position_step = 1e-6;  ///< metres per encoder count (0x6064)
  double command_step = 1e-5;   ///< drive-command units per count (0x2000)
  /// Software position limits 0x607D:01/02 at power-on [counts]; both 0: none (CiA 402).
  std::array<std::int32_t, 2> software_limits{};
  AxisPlantConfig plant;
};

struct DriveFaults {
  double drop_fraction = 0.0;         ///< of the frames the drives send
  int delay_syncs = 0;                ///< TPDO1 sent this many SYNCs late
  double heartbeat_stop_after = 0.0;  ///< s after start; 0: never
  int heartbeat_stop_trial = -1;  ///< from this trial's sample below on: no heartbeat; -1: never
  int heartbeat_stop_sample = 0;
  int emcy_trial = -1;  ///< trial in which to raise an EMCY; -1: never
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
  /// SDO faults (--sdo-fault; faults.sdo): what the node answers to an SDO request for one
  /// object, so that the master's commissioning errors can be tested.
  struct Sdo {
    enum class Kind : std::uint8_t {
      no_answer,   ///< the request is never answered
      abort,       ///< answered with abort `value` (an SDO abort code)
      wrong_value  ///< writes are accepted, reads report `value` instead of what is stored
    } kind = Kind::no_answer;
    unsigned node = 0;  ///< 0: every node
    std::uint16_t index = 0;
    std::uint8_t subindex = 0;
    std::uint32_t value = 0;
  };
  std::vector<Sdo> sdo;
  /// A homing by method that fails (faults.homing): error sets statusword bit 13, stall never
  /// attains, at the homing that would start `trial` (-1: every homing) of `node` (0: the first).
  struct Homing {
    enum class Kind : std::uint8_t { none, error, stall } kind = Kind::none;
    unsigned node = 0;
    int trial = -1;
  } homing;
};

/// The identity object 0x1018 the nodes report (the serial number is each node's id added to
/// serial_base, so that two nodes differ as two real drives would).
struct DriveIdentity {
  std::uint32_t vendor_id = 0x00000A1F;
  std::uint32_t product_code = 0x00000402;
  std::uint32_t revision = 0x00010000;
  std::uint32_t serial_base = 0x00001000;
};

struct DriveSimConfig {
  std::vector<DriveAxisConfig> axes;
  std::uint64_t seed = 1;
  double heartbeat_period = 0.1;  ///< s
  int first_trial = 0;
  DriveIdentity identity;
  DriveFaults faults;
};

/// The simulated tool's life: the plants lose `wear` of their gain per trial (b_i = b_0 (1 -
/// wear i), spec section 2), so the first trial index at which an axis's gain is gone, and that
/// axis's name. {-1, ""}: no axis wears.
struct GainLifetime {
  int trial = -1;
  std::string axis;
};
GainLifetime gain_lifetime(const DriveSimConfig& config);

}  // namespace akfilc::drive

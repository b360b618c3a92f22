#pragma once
// Commissioning one drive by SDO at bring-up (docs/can-protocol.md, "Commissioning"): a plan of
// reads and writes built from the configuration before the loop starts, run by one SdoClient per
// node, one transfer at a time, each write read back. Every failure (no answer, abort, a value
// read back that differs) stops it with a SdoFailure that names node, object and values. The
// run needs no allocation: the loop thread drives it, and nothing is sent to move the drive.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <akfilc/can/canopen.hpp>
#include <akfilc/drive/sdo_client.hpp>
#include <akfilc/drive/sdo_failure.hpp>

namespace akfilc::drive {

/// A value to write (docs/configuration.md, axes[].sdo), read back after.
struct SdoWrite {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 4;             ///< 1, 2 or 4 bytes
  std::uint32_t value = 0;           ///< the bytes as an unsigned little-endian value
  std::uint16_t data_type = 0x0007;  ///< CiA 306 DataType (0x0005 UNSIGNED8, ...): for the EDS
};

/// How an axis homes before each trial (homing.hpp): by the edge, or by a CiA 402 method whose
/// objects the commissioning writes.
struct HomingConfig {
  enum class Kind : std::uint8_t { edge, method } kind = Kind::edge;
  std::int8_t method = 37;  ///< 0x6098, written at bring-up
  double timeout = 30.0;    ///< s from the start of the homing to the cyclic mode back
  std::uint32_t speed = 0;  ///< 0x6099:01 [position units/s], written at bring-up; 0: the drive's
};

/// The identity 0x1018 the configuration expects; unset entries are read, not checked.
struct ExpectedIdentity {
  std::optional<std::uint32_t> vendor_id, product_code, revision, serial;
};

struct CommissioningStep {
  enum class Op : std::uint8_t { read, write } op = Op::read;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 4;
  std::uint32_t value = 0;           ///< write: the value; read: the value expected
  std::uint32_t mask = 0xFFFFFFFF;   ///< the bits compared; 0: nothing (a read for the record)
  bool identity = false;             ///< an identity object checked against the configuration
  std::uint16_t data_type = 0x0007;  ///< CiA 306 DataType the master reads or writes
  /// read: how the value is judged. equal: the masked bits equal value; travel_min/_max: a
  /// software position limit 0x607D (INTEGER32) that must not cut into the trial's travel, value
  /// its lowest / highest position in counts (both limits 0: the drive sets none).
  /// position_unit: the SI unit position 0x60A8 (UNSIGNED32: the exponent in bits 24-31, the
  /// unit in 16-23, 0x01 metre) must be the configured position step where it is a length;
  /// value: the step's own encoding, 0 where it is no power of ten of a metre.
  enum class Check : std::uint8_t {
    equal,
    travel_min,
    travel_max,
    position_unit
  } check = Check::equal;
  /// An object the drive may lack: a read answered "no object" or "no sub-index", or a mapping
  /// entry refused as not mappable, is skipped.
  bool optional = false;
};

/// What the master writes to one node (node id, cycle period [s], heartbeat producer time [s]):
/// the PDO communication and mapping parameters of RPDO1/TPDO1 (synchronous), 0x1006, 0x60C2,
/// 0x1017, the extra writes, then modes of operation 0x6060 (checked in 0x6061).
struct CommissioningConfig {
  unsigned node = 1;
  double period = 0.01;
  double heartbeat_producer = 0.1;
  std::int8_t mode = can::canopen::kModeDriveCommand;
  ExpectedIdentity identity;
  std::vector<SdoWrite> writes;
  /// The positions the trials move through, in counts of 0x6064 (lowest, highest): checked
  /// against the drive's software position limits 0x607D where it reports them.
  std::optional<std::array<std::int32_t, 2>> travel;
  /// Metres per count of 0x6064, checked against 0x60A8 where the drive has it; 0: unchecked.
  double position_step = 0.0;
  /// By method: 0x6098 is written, and 0x6099:01 where the speed is not 0.
  HomingConfig homing{};
};
std::vector<CommissioningStep> commissioning_plan(const CommissioningConfig& c);
/// 0x6060 written and 0x6061 read back: a switch of the mode of operation (homing.hpp).
std::vector<CommissioningStep> mode_switch_plan(std::int8_t mode);
/// 0x60A8's value for a position step of a power of ten of a metre (1e-6: 0xFA010000), else 0.
std::uint32_t si_unit_position(double position_step) noexcept;

/// 0x60C2 for a period: value (1..255) and index (value 10^index s), the coarsest index that
/// gives the period exactly: 0.01 s -> 1, -2; 0.0025 s -> 25, -4.
void interpolation_period(double period, std::uint8_t& value, std::int8_t& index) noexcept;

class Commissioning {
 public:
  enum class Status : std::uint8_t { pending, done, failed };

  Commissioning() = default;
  Commissioning(std::uint8_t node, std::vector<CommissioningStep> plan, SdoTiming timing);

  /// From the first step (again, after the node rebooted).
  void begin(double now) noexcept;
  /// A frame from the node's SDO server: the next frame to send, if any.
  std::optional<can::Frame> on_response(const can::canopen::Sdo& s, double now) noexcept;
  /// Time passes: the first request, a retry, or the timeout abort.
  std::optional<can::Frame> on_time(double now) noexcept;
  /// The bring-up ran out of time: fail with the transfer in progress.
  void give_up() noexcept;

  Status status() const noexcept { return status_; }
  const SdoFailure& failure() const noexcept { return failure_; }
  std::size_t steps() const noexcept { return plan_.size(); }
  std::size_t steps_done() const noexcept { return at_; }
  /// The identity read (0x1018:01..04), valid once done.
  const std::array<std::uint32_t, 4>& identity() const noexcept { return identity_; }

 private:
  std::optional<can::Frame> start_step(double now) noexcept;
  std::optional<can::Frame> after_transfer(double now) noexcept;
  std::optional<can::Frame> next_step(double now) noexcept;
  bool check_value(const CommissioningStep& s, std::uint32_t v) noexcept;
  bool check_travel(const CommissioningStep& s, std::int32_t max) noexcept;
  bool check_unit(const CommissioningStep& s, std::uint32_t v) noexcept;
  void fail_value(SdoFailure::Kind kind, std::uint8_t subindex, std::uint32_t expected,
                  std::uint32_t actual, std::uint32_t mask) noexcept;
  /// The number of mapped objects written after entries were left out, else the step's value.
  std::uint32_t value_of(const CommissioningStep& s) const noexcept;
  static bool is_mapping_count(const CommissioningStep& s) noexcept;
  void fail_from_client() noexcept;
  SdoFailure base_failure() const noexcept;

  std::uint8_t node_ = 1;
  std::vector<CommissioningStep> plan_;
  SdoClient client_;
  Status status_ = Status::pending;
  std::size_t at_ = 0;
  bool reading_back_ = false;  ///< the write of step at_ is done; its read-back is in progress
  bool started_ = false;
  bool answered_ = false;  ///< the node has answered once since begin()
  SdoFailure failure_;
  std::array<std::uint32_t, 4> identity_{};
  std::int32_t limit_min_ = 0;        ///< 0x607D:01 as read, for the check of :02
  std::uint8_t skipped_entries_ = 0;  ///< optional mapping entries the drive refused, this PDO
};

}  // namespace akfilc::drive

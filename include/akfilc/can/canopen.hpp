#pragma once
// The drive protocol: the subset of CANopen (CiA 301 communication, CiA 402 drive profile) that
// the controller and the axis drives speak, as pure encode/decode of Frames. Knows no sockets.
//
// Frame mapping (standard 11-bit identifiers, predefined connection set of CiA 301, all
// multi-byte values little-endian):
//
//   message     COB-ID        dlc  data
//   NMT         0x000         2    command (0x01 start, 0x02 stop, 0x80 pre-operational,
//                                  0x81 reset node, 0x82 reset communication), node (0: all)
//   SYNC        0x080         0|1  - or the SYNC counter u8 1..240 (CiA 301, 0x1019)
//   EMCY        0x080 + node  8    error code u16 (0x1003), error register u8 (0x1001),
//                                  5 manufacturer-specific bytes
//   TPDO1       0x180 + node  6|7  statusword u16 (0x6041), position actual value i32 (0x6064),
//                                  encoder counts, [SYNC counter u8 (0x2001:00, below)];
//                                  drive -> controller, once per SYNC
//   RPDO1       0x200 + node  6    controlword u16 (0x6040), the command i32: target position
//                                  (0x607A) in cyclic synchronous position mode, or drive
//                                  command (0x2000, below); controller -> drive, applied at the
//                                  next SYNC
//   SDO         0x580 + node  8    server -> client, 0x600 + node: client -> server (sdo.hpp)
//   heartbeat   0x700 + node  1    NMT state (0x00 boot-up, 0x04 stopped, 0x05 operational,
//                                  0x7F pre-operational)
//
// The target object of RPDO1 follows the axis's mode. In cyclic synchronous position mode
// (0x6060 = 8, CiA 402) it is the target position 0x607A (INTEGER32, position units as 0x6064):
// the learned input is the set-point of the drive's own servo loop, the usual way ILC is added to
// an industrial axis. In the raw mode it is the manufacturer-specific object 0x2000:00 "drive
// command" (INTEGER32, counts of the axis' input scale) with 0x6060 = -1: the drive applies the
// command as its plant input, as the paper's plants take it. Velocity (0x60FF) and torque
// (0x6071, INTEGER16) set-points are not offered: see docs/can-protocol.md.
//
// The optional 7th byte of TPDO1, manufacturer object 0x2001:00 "sample SYNC counter", echoes the
// counter of the SYNC whose sample the PDO carries. With it the controller can tell a late reply
// from the current one and never takes sample k for sample k+1; a drive that maps only 6 bytes
// is accepted (counter 0: unknown).

#include <array>
#include <compare>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <variant>

#include <akfilc/can/frame.hpp>
#include <akfilc/can/sdo.hpp>

namespace akfilc::can::canopen {

inline constexpr std::uint16_t kControlwordObject = 0x6040;
inline constexpr std::uint16_t kStatuswordObject = 0x6041;
inline constexpr std::uint16_t kPositionActualValueObject = 0x6064;
inline constexpr std::uint16_t kDriveCommandObject = 0x2000;    // RPDO1's target, see above
inline constexpr std::uint16_t kTargetPositionObject = 0x607A;  // ... in csp
inline constexpr std::int8_t kModeDriveCommand = -1;            // 0x6060 value for that mode
inline constexpr std::int8_t kModeCsp = 8;     // 0x6060: cyclic synchronous position (CiA 402)
inline constexpr std::int8_t kModeHoming = 6;  // 0x6060: homing mode (CiA 402-2 section 10)
inline constexpr std::uint16_t kHomingMethodObject = 0x6098;  // INTEGER8
inline constexpr std::uint16_t kHomingSpeedsObject = 0x6099;  // :01 search for the switch, u32

/// The object RPDO1's command maps in a mode of operation (0x6060), see above.
[[nodiscard]] constexpr std::uint16_t command_object(std::int8_t mode) noexcept {
  return mode == kModeCsp ? kTargetPositionObject : kDriveCommandObject;
}
/// RPDO1's second mapping entry (CiA 301: index, subindex 0, 32 bits) in a mode.
[[nodiscard]] constexpr std::uint32_t command_mapping(std::int8_t mode) noexcept {
  return (std::uint32_t{command_object(mode)} << 16) | 0x20U;
}

// The broadcast COB-IDs, then the bases of the per-node ones (base + node id).
inline constexpr std::uint32_t kNmtId = 0x000, kSyncId = 0x080;
inline constexpr std::uint32_t kEmcyBase = 0x080, kTpdo1Base = 0x180, kRpdo1Base = 0x200,
                               kHeartbeatBase = 0x700;
inline constexpr std::uint8_t kPdo1Dlc = 6;

// A CANopen node id, 1..127 by construction.
class NodeId {
 public:
  static constexpr std::uint8_t kMin = 1;
  static constexpr std::uint8_t kMax = 127;

  [[nodiscard]] static constexpr bool is_valid(unsigned value) noexcept {
    return value >= kMin && value <= kMax;
  }
  // For values from outside (configuration, frames): empty when out of range.
  [[nodiscard]] static constexpr std::optional<NodeId> from(unsigned value) noexcept {
    if (!is_valid(value)) {
      return std::nullopt;
    }
    return NodeId(static_cast<std::uint8_t>(value), Checked{});
  }
  // For values known to be valid; throws std::out_of_range otherwise (a compile error when
  // constant-evaluated, so NodeId(0) in a constexpr context does not build).
  constexpr explicit NodeId(unsigned value) : value_(check(value)) {}

  [[nodiscard]] constexpr std::uint8_t value() const noexcept { return value_; }
  friend constexpr auto operator<=>(NodeId, NodeId) noexcept = default;

 private:
  struct Checked {};
  constexpr NodeId(std::uint8_t value, Checked) noexcept : value_(value) {}
  static constexpr std::uint8_t check(unsigned value);
  std::uint8_t value_;
};

// A node's COB-ID in the predefined connection set: its message's base plus the node id.
[[nodiscard]] constexpr std::uint32_t cob_id(std::uint32_t base, NodeId node) noexcept {
  return base + node.value();
}

enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};

// The NMT state a heartbeat reports.
enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
};

struct Nmt {
  NmtCommand command = NmtCommand::start;
  std::optional<NodeId> node;  // empty: every node (node 0 on the wire)
  friend bool operator==(const Nmt&, const Nmt&) = default;
};
struct Sync {
  std::uint8_t counter = 0;  // 0: no counter (dlc 0); else 1..240 (dlc 1)
  friend bool operator==(const Sync&, const Sync&) = default;
};
struct Heartbeat {
  NodeId node{1};
  NmtState state = NmtState::boot_up;
  friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};
struct Emcy {
  NodeId node{1};
  std::uint16_t error_code = 0;     // 0x0000: error reset / no error
  std::uint8_t error_register = 0;  // 0x1001
  std::array<std::uint8_t, 5> manufacturer{};
  friend bool operator==(const Emcy&, const Emcy&) = default;
};
struct Rpdo1 {
  NodeId node{1};
  std::uint16_t controlword = 0;
  std::int32_t command = 0;  // 0x607A target position or 0x2000 drive command, counts
  friend bool operator==(const Rpdo1&, const Rpdo1&) = default;
};
struct Tpdo1 {
  NodeId node{1};
  std::uint16_t statusword = 0;
  std::int32_t position = 0;      // 0x6064 position actual value, encoder counts
  std::uint8_t sync_counter = 0;  // 0x2001 the SYNC this sample answers; 0: not mapped (dlc 6)
  friend bool operator==(const Tpdo1&, const Tpdo1&) = default;
};

using Message = std::variant<Nmt, Sync, Heartbeat, Emcy, Rpdo1, Tpdo1, Sdo>;

Frame encode(const Nmt& m) noexcept;
Frame encode(const Sync& m) noexcept;
Frame encode(const Heartbeat& m) noexcept;
Frame encode(const Emcy& m) noexcept;
Frame encode(const Rpdo1& m) noexcept;
Frame encode(const Tpdo1& m) noexcept;
Frame encode(const Sdo& m) noexcept;
Frame encode(const Message& m) noexcept;

// Why a frame is not a message of this protocol.
enum class Reject : std::uint8_t {
  unknown_id,           // a COB-ID outside the mapping above (other PDOs, TIME, LSS, ...)
  invalid_node_id,      // 0x180/0x200/0x700 (node 0), or an NMT addressed to a node > 127
  wrong_dlc,            // NMT, SYNC, heartbeat, EMCY, SDO of the wrong length; a PDO over 6
  truncated_pdo,        // a PDO shorter than its 6 mapped bytes
  unknown_nmt_command,  // NMT command byte not one of the five
  unknown_nmt_state,    // heartbeat state byte not one of the four
  extended_frame,       // CANopen uses 11-bit identifiers only
  remote_frame,         // RTR: not used by this subset
  error_frame,          // a controller report, not a message
  bad_sync_counter,     // a SYNC or TPDO1 counter byte outside 1..240
  sdo_unknown_command,  // SDO command specifier 7 (or 5/6 on the server's channel)
  sdo_block_transfer,   // SDO block upload/download: not part of this subset
  sdo_bad_segment,      // SDO segment that is not the last but carries fewer than 7 bytes
};
inline constexpr std::size_t kRejectCount = 13;
inline constexpr std::uint8_t kSyncCounterMax = 240;  // CiA 301 0x1019 upper bound
std::string_view to_string(Reject reason) noexcept;

// A decoded message, or the reason there is none.
class DecodeResult {
 public:
  DecodeResult(Message m) noexcept : value_(m) {}  // NOLINT(google-explicit-constructor)
  DecodeResult(Reject r) noexcept : value_(r) {}   // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool ok() const noexcept { return value_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }
  // Precondition: ok().
  [[nodiscard]] const Message& message() const noexcept { return *std::get_if<Message>(&value_); }
  // Precondition: !ok().
  [[nodiscard]] Reject reason() const noexcept { return *std::get_if<Reject>(&value_); }
  // The message if it is a T, else nullptr: `if (auto* t = r.get<Tpdo1>()) ...`.
  template <typename T>
  [[nodiscard]] const T* get() const noexcept {
    const auto* m = std::get_if<Message>(&value_);
    return m ? std::get_if<T>(m) : nullptr;
  }

 private:
  std::variant<Message, Reject> value_;
};

namespace detail {
// The SDO part of decode (sdo.cpp): a frame on node's SDO channel.
DecodeResult decode_sdo(NodeId node, bool to_server, const Frame& f) noexcept;
}  // namespace detail

// Stateless decoding. Never reads past dlc, so any frame is safe to pass.
DecodeResult decode(const Frame& frame) noexcept;

// Decoding that counts what it rejected, per reason, for a node's diagnostics. Not
// thread-safe: one per receiving thread.
class Decoder {
 public:
  DecodeResult decode(const Frame& frame) noexcept;
  [[nodiscard]] std::uint64_t accepted() const noexcept { return accepted_; }
  [[nodiscard]] std::uint64_t rejected(Reject reason) const noexcept {
    return rejected_[static_cast<std::size_t>(reason)];
  }
  [[nodiscard]] std::uint64_t rejected_total() const noexcept;

 private:
  std::uint64_t accepted_ = 0;
  std::array<std::uint64_t, kRejectCount> rejected_{};
};

constexpr std::uint8_t NodeId::check(unsigned value) {
  if (!is_valid(value)) {
    throw std::out_of_range("CANopen node id must be 1..127");
  }
  return static_cast<std::uint8_t>(value);
}

}  // namespace akfilc::can::canopen

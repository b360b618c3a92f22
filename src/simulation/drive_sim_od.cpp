// The simulated node's object dictionary: the objects of docs/can-protocol.md ("Object
// dictionary of the simulated drive") with their power-on values, and the PDO rules of CiA 301
// 7.5.2.35-38 that a write must keep.

#include <akfilc/can/canopen.hpp>
#include <akfilc/simulation/drive_sim_od.hpp>

namespace akfilc::drive {

namespace co = can::canopen;
namespace abort_code = can::canopen::sdo_abort_code;

namespace {

// The one layout the simulated node can map (the codec's RPDO1/TPDO1): entry k of each list;
// RPDO1's command is the drive command (raw mode) or, in csp, the target position.
constexpr std::uint32_t kRpdoEntries[] = {0x60400010, co::command_mapping(co::kModeDriveCommand)};
constexpr std::uint32_t kTpdoEntries[] = {0x60410010, 0x60640020, 0x20010008};

bool pdo_valid(const ObjectDictionary& od, std::uint16_t comm) noexcept {
  return (static_cast<std::uint32_t>(od.get(comm, 1)) & kPdoInvalid) == 0;
}

std::uint32_t check_mapping(const ObjectDictionary& od, const OdEntry& e, std::int64_t v,
                            const std::uint32_t* layout, std::size_t n) {
  // CiA 301: the mapping changes only while the PDO is invalid (COB-ID bit 31).
  if (pdo_valid(od, static_cast<std::uint16_t>(e.index - 0x200))) return abort_code::kDeviceState;
  if (e.subindex == 0) return static_cast<std::size_t>(v) > n ? abort_code::kPdoLength : 0;
  if (od.get(e.index, 0) != 0) return abort_code::kDeviceState;  // count first set to 0
  const auto entry = static_cast<std::uint32_t>(v);
  if (e.index == 0x1600 && e.subindex == 2 && entry == co::command_mapping(co::kModeCsp)) return 0;
  return e.subindex <= n && entry == layout[e.subindex - 1] ? 0 : abort_code::kNotMappable;
}

std::uint32_t check_cob_id(const OdEntry& e, std::int64_t v, std::uint32_t base, unsigned node) {
  // Only the predefined connection set's COB-ID, valid or not (bit 30, no RTR, is free).
  const auto id = static_cast<std::uint32_t>(v) & ~(kPdoInvalid | kPdoNoRtr);
  (void)e;
  return id == base + node ? 0 : abort_code::kInvalidValue;
}

std::uint32_t check_write(const ObjectDictionary& od, const OdEntry& e, std::int64_t v) {
  const auto node = static_cast<unsigned>(od.get(kNodeIdObject, 0));
  switch (e.index) {
    case 0x1400:
      return e.subindex == 1 ? check_cob_id(e, v, co::kRpdo1Base, node) : 0;
    case 0x1800:
      return e.subindex == 1 ? check_cob_id(e, v, co::kTpdo1Base, node) : 0;
    case 0x1600:
      return check_mapping(od, e, v, kRpdoEntries, std::size(kRpdoEntries));
    case 0x1A00:
      return check_mapping(od, e, v, kTpdoEntries, std::size(kTpdoEntries));
    case 0x6060:
      // The modes this node has: the manufacturer's drive command (-1), cyclic synchronous
      // position (8), homing (6); 0, no mode.
      return v == co::kModeDriveCommand || v == co::kModeCsp || v == co::kModeHoming || v == 0
                 ? 0
                 : abort_code::kInvalidValue;
    case co::kHomingMethodObject:
      // The methods it has: 17-30 (a switch, here at x0, reached by a move), 35 and 37
      // (the current position); 0, none.
      return v == 0 || (v >= 17 && v <= 30) || v == 35 || v == 37 ? 0 : abort_code::kInvalidValue;
    default:
      return 0;
  }
}

void add_range(ObjectDictionary& od, std::uint16_t index, std::uint8_t sub, OdType t,
               std::int64_t lo, std::int64_t hi, std::int64_t value) {
  od.add(OdEntry{index, sub, t, OdAccess::rw, lo, hi, value, {}, 0});
}

void add_pdo(ObjectDictionary& od, std::uint16_t comm, std::uint32_t cob_id,
             const std::uint32_t* layout, std::size_t n) {
  od.add_number(comm, 0, OdType::u8, OdAccess::constant, 2);
  od.add_number(comm, 1, OdType::u32, OdAccess::rw, cob_id);
  od.add_number(comm, 2, OdType::u8, OdAccess::rw, 1);  // synchronous, every SYNC
  const auto map = static_cast<std::uint16_t>(comm + 0x200);
  add_range(od, map, 0, OdType::u8, 0, 8, static_cast<std::int64_t>(n));
  for (std::uint8_t k = 1; k <= 8; ++k)
    od.add_number(map, k, OdType::u32, OdAccess::rw, k <= n ? layout[k - 1] : 0);
}

void add_string(ObjectDictionary& od, std::uint16_t index, OdAccess access, std::string text,
                std::size_t max_length) {
  od.add(OdEntry{index, 0, OdType::visible_string, access, 0, 0, 0, std::move(text), max_length});
}

}  // namespace

ObjectDictionary make_drive_dictionary(unsigned node, const DriveIdentity& id,
                                       double heartbeat_period,
                                       std::array<std::int32_t, 2> software_limits,
                                       std::uint32_t si_unit_position) {
  ObjectDictionary od;
  od.add_number(0x1000, 0, OdType::u32, OdAccess::constant, 0x00020192);  // CiA 402 servo drive
  od.add_number(0x1001, 0, OdType::u8, OdAccess::ro, 0);
  od.add_number(0x1006, 0, OdType::u32, OdAccess::rw, 0);
  add_string(od, 0x1008, OdAccess::constant, "akf-ilc simulated drive", 0);
  add_range(od, 0x1017, 0, OdType::u16, 0, 0xFFFF,
            static_cast<std::int64_t>(heartbeat_period * 1000.0 + 0.5));
  od.add_number(0x1018, 0, OdType::u8, OdAccess::constant, 4);
  od.add_number(0x1018, 1, OdType::u32, OdAccess::ro, id.vendor_id);
  od.add_number(0x1018, 2, OdType::u32, OdAccess::ro, id.product_code);
  od.add_number(0x1018, 3, OdType::u32, OdAccess::ro, id.revision);
  od.add_number(0x1018, 4, OdType::u32, OdAccess::ro, id.serial_base + node);
  add_pdo(od, 0x1400, co::kRpdo1Base + node, kRpdoEntries, std::size(kRpdoEntries));
  add_pdo(od, 0x1800, co::kTpdo1Base + node, kTpdoEntries, std::size(kTpdoEntries));
  od.add_number(co::kDriveCommandObject, 0, OdType::i32, OdAccess::rw, 0);
  od.add_number(0x2001, 0, OdType::u8, OdAccess::ro, 0);
  add_string(od, 0x2100, OdAccess::rw, "", 32);
  od.add_number(kNodeIdObject, 0, OdType::u8, OdAccess::ro, node);
  od.add_number(co::kControlwordObject, 0, OdType::u16, OdAccess::rw, 0);
  od.add_number(co::kStatuswordObject, 0, OdType::u16, OdAccess::ro, 0);
  od.add_number(0x6060, 0, OdType::i8, OdAccess::rw, co::kModeDriveCommand);
  od.add_number(0x6061, 0, OdType::i8, OdAccess::ro, co::kModeDriveCommand);
  od.add_number(co::kPositionActualValueObject, 0, OdType::i32, OdAccess::ro, 0);
  od.add_number(co::kTargetPositionObject, 0, OdType::i32, OdAccess::rw, 0);
  od.add_number(0x607D, 0, OdType::u8, OdAccess::constant, 2);
  od.add_number(0x607D, 1, OdType::i32, OdAccess::rw, software_limits[0]);
  od.add_number(0x607D, 2, OdType::i32, OdAccess::rw, software_limits[1]);
  od.add_number(0x6065, 0, OdType::u32, OdAccess::rw, 1000);  // following error window, counts
  od.add_number(0x60A8, 0, OdType::u32, OdAccess::ro, si_unit_position);
  od.add_number(co::kHomingMethodObject, 0, OdType::i8, OdAccess::rw, 0);
  od.add_number(co::kHomingSpeedsObject, 0, OdType::u8, OdAccess::constant, 2);
  od.add_number(co::kHomingSpeedsObject, 1, OdType::u32, OdAccess::rw, 100000);  // counts/s
  od.add_number(co::kHomingSpeedsObject, 2, OdType::u32, OdAccess::rw, 10000);
  add_range(od, 0x6072, 0, OdType::u16, 0, 3000, 1000);  // max torque, per mille rated
  od.add_number(0x60C2, 0, OdType::u8, OdAccess::constant, 2);
  od.add_number(0x60C2, 1, OdType::u8, OdAccess::rw, 0);
  add_range(od, 0x60C2, 2, OdType::i8, -128, 63, -3);
  od.set_write_check(check_write);
  return od;
}

}  // namespace akfilc::drive

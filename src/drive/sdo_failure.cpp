#include <cstdio>

#include <akfilc/can/sdo.hpp>
#include <akfilc/drive/sdo_failure.hpp>

namespace akfilc::drive {

namespace {

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*X", digits, v);
  return b;
}

std::string pdo_name(std::uint16_t index, std::uint8_t sub) {
  const bool transmit = index >= 0x1800;
  const unsigned base =
      transmit ? (index >= 0x1A00 ? 0x1A00 : 0x1800) : (index >= 0x1600 ? 0x1600 : 0x1400);
  const std::string pdo =
      std::string(transmit ? "TPDO" : "RPDO") + std::to_string(index - base + 1);
  if (base == 0x1400 || base == 0x1800) {
    if (sub == 1) return pdo + " COB-ID";
    if (sub == 2) return pdo + " transmission type";
    return pdo + " communication parameter";
  }
  if (sub == 0) return pdo + " number of mapped objects";
  return pdo + " mapping entry " + std::to_string(sub);
}

}  // namespace

std::string object_name(std::uint16_t index, std::uint8_t sub) {
  static const char* const kIdentity[] = {"identity: number of entries", "identity: vendor id",
                                          "identity: product code", "identity: revision number",
                                          "identity: serial number"};
  if (index >= 0x1400 && index < 0x1C00) return pdo_name(index, sub);
  switch (index) {
    case 0x1000:
      return "device type";
    case 0x1006:
      return "communication cycle period";
    case 0x1008:
      return "manufacturer device name";
    case 0x1017:
      return "heartbeat producer time";
    case 0x1018:
      return sub <= 4 ? kIdentity[sub] : "identity";
    case 0x2000:
      return "drive command";
    case 0x6040:
      return "controlword";
    case 0x6041:
      return "statusword";
    case 0x6060:
      return "modes of operation";
    case 0x6061:
      return "modes of operation display";
    case 0x6064:
      return "position actual value";
    case 0x607A:
      return "target position";
    case 0x607D:
      return sub == 1 ? "software position limit min" : "software position limit max";
    case 0x6098:
      return "homing method";
    case 0x60A8:
      return "SI unit position";
    case 0x6099:
      return sub == 1 ? "homing speed during search for switch" : "homing speeds";
    case 0x60C2:
      return sub == 1 ? "interpolation time period value" : "interpolation time index";
    default:
      return "object";
  }
}

std::string describe(const SdoFailure& f) {
  char obj[16];
  std::snprintf(obj, sizeof obj, "0x%04X:%02X", f.index, f.subindex);
  const std::string what = std::string(obj) + " (" + object_name(f.index, f.subindex) + ")";
  const std::string node = "node " + std::to_string(f.node) + ": ";
  const std::string verb = f.writing ? "writing " : "reading ";
  switch (f.kind) {
    case SdoFailure::Kind::none:
      return node + "no failure";
    case SdoFailure::Kind::timeout:
      return node + "no SDO answer " + verb + what + " (" + std::to_string(f.attempts) +
             (f.attempts == 1 ? " try)" : " tries)");
    case SdoFailure::Kind::aborted:
      return node + "SDO abort " + hex(f.abort_code, 8) + " (" +
             std::string(can::canopen::sdo_abort_name(f.abort_code)) + ") " + verb + what;
    case SdoFailure::Kind::protocol:
      return node + "SDO protocol error " + verb + what + ": the master aborted with " +
             hex(f.abort_code, 8) + " (" + std::string(can::canopen::sdo_abort_name(f.abort_code)) +
             ")";
    case SdoFailure::Kind::mismatch:
      if (f.identity) {
        return node + what + " is " + hex(f.actual, 8) + ", the configuration expects " +
               hex(f.expected, 8);
      }
      return node + what + " read back " + hex(f.actual & f.mask, 8) + ", expected " +
             hex(f.expected & f.mask, 8) +
             (f.mask != 0xFFFFFFFF ? " (bits " + hex(f.mask, 8) + " compared)" : "");
    case SdoFailure::Kind::unit: {
      const auto exponent = [](std::uint32_t v) { return static_cast<std::int8_t>(v >> 24); };
      return node + what + " is " + hex(f.actual, 8) + ": the drive counts 0x6064 in 1e" +
             std::to_string(exponent(f.actual)) + " m, but axes[].position_step is " +
             (f.expected != 0 ? "1e" + std::to_string(exponent(f.expected)) + " m"
                              : "no power of ten of a metre");
    }
    case SdoFailure::Kind::limit: {
      const auto limit = static_cast<std::int32_t>(f.actual);
      const auto travel = static_cast<std::int32_t>(f.expected);
      return node + what + " is " + std::to_string(limit) + " counts, " +
             (f.subindex == 1 ? "above the lowest" : "below the highest") +
             " position the trials reach (" + std::to_string(travel) +
             " counts of 0x6064): the drive would stop the axis mid-trial";
    }
  }
  return node + "?";
}

}  // namespace akfilc::drive

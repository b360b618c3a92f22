#pragma once
// Why a drive's commissioning by SDO failed: plain data, so that the loop thread can hand it to
// the slow side in a fault event, which words it with describe().

#include <cstdint>
#include <string>

namespace akfilc::drive {

struct SdoFailure {
  enum class Kind : std::uint8_t {
    none,
    timeout,   ///< no answer after every attempt (or within the bring-up timeout)
    aborted,   ///< the drive aborted the transfer (abort_code)
    protocol,  ///< the drive's answer broke the SDO protocol; the master aborted (abort_code)
    mismatch,  ///< the value read back (actual) is not the one written or expected
    limit,     ///< a software position limit (actual) cuts into the trial's travel (expected)
    unit,      ///< 0x60A8 (actual) is another length unit than position_step's (expected, 0: none)
  } kind = Kind::none;
  std::uint8_t node = 0;
  bool writing = false;  ///< the transfer that failed was a write (else a read)
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint32_t expected = 0;       ///< mismatch: what was written or is expected
  std::uint32_t actual = 0;         ///< mismatch: what the drive reported
  std::uint32_t mask = 0xFFFFFFFF;  ///< mismatch: the bits that were compared
  std::uint32_t abort_code = 0;
  std::uint8_t attempts = 0;
  bool identity = false;  ///< mismatch of an identity object against the configuration
};

/// The object's name in CiA 301/402 words ("TPDO1 mapping entry 2", "heartbeat producer time"),
/// or "object" for one this master does not know.
std::string object_name(std::uint16_t index, std::uint8_t subindex);
/// One line for an operator: node, object (index:sub and name), values or abort code and name.
std::string describe(const SdoFailure& f);

}  // namespace akfilc::drive

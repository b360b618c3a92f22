#pragma once
// CiA 301 SDO (service data objects) as plain values: expedited and segmented upload/download,
// and abort with the abort codes of CiA 301 table 22. Encode/decode only; the client's state
// machine is in the driver layer (include/akfilc/drive/sdo_client.hpp), the server's in the
// simulated drive. Block transfer is not part of this subset (rejected when decoded).
//
//   channel           COB-ID        dlc  byte 0 (command)                 bytes 1-3     4-7
//   client -> server  0x600 + node  8    ccs<<5 | ...                     index, sub    data
//   server -> client  0x580 + node  8    scs<<5 | ...                     index, sub    data
//
//   command                  cs  byte 0 bits                       data
//   initiate download req.   1   n(3..2) e(1) s(0)                 expedited: 4-n bytes;
//                                                                  segmented: size u32 (if s)
//   initiate download resp.  3   -                                 -
//   download segment req.    0   t(4) n(3..1) c(0)                 bytes 1..7-n
//   download segment resp.   1   t(4)                              -
//   initiate upload req.     2   -                                 -
//   initiate upload resp.    2   n e s as initiate download req.   as initiate download req.
//   upload segment req.      3   t(4)                              -
//   upload segment resp.     0   t n c as download segment req.    bytes 1..7-n
//   abort                    4   -                                 abort code u32

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace akfilc::can::canopen {

inline constexpr std::uint32_t kSdoTxBase = 0x580;  // server -> client (responses)
inline constexpr std::uint32_t kSdoRxBase = 0x600;  // client -> server (requests)
inline constexpr std::size_t kSdoExpeditedMax = 4;  // bytes in an initiate frame
inline constexpr std::size_t kSdoSegmentMax = 7;    // bytes in a segment

enum class SdoCommand : std::uint8_t {
  download_request,  // initiate download (write), client -> server
  download_response,
  download_segment_request,
  download_segment_response,
  upload_request,  // initiate upload (read), client -> server
  upload_response,
  upload_segment_request,
  upload_segment_response,
  abort,  // either direction
};
std::string_view to_string(SdoCommand command) noexcept;

// One SDO frame. Fields a command does not use stay zero/false, so that a decoded frame compares
// equal to the value it was encoded from.
struct Sdo {
  std::uint8_t node = 1;  // 1..127 (a NodeId's value; kept plain so that Sdo is an aggregate)
  SdoCommand command = SdoCommand::upload_request;
  bool to_server = true;    // COB-ID 0x600 + node; false: 0x580 + node (only free for abort)
  std::uint16_t index = 0;  // initiate requests and responses, abort
  std::uint8_t subindex = 0;
  bool expedited = false;       // initiate with data: the data is in this frame
  bool size_indicated = false;  // initiate: size (segmented) or length (expedited) is given
  std::uint32_t size = 0;       // segmented initiate: total bytes to transfer
  std::uint8_t length = 0;      // bytes in data: expedited 1..4 (4 if no size), segment 0..7
  std::array<std::uint8_t, kSdoSegmentMax> data{};
  bool toggle = false;  // segments: alternates from 0
  bool last = false;    // segments: no more follow (c)
  std::uint32_t abort_code = 0;
  friend bool operator==(const Sdo&, const Sdo&) = default;
};

// Builders for the frames a client and a server send. `bytes` little-endian as CANopen has it.
Sdo sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept;
// Expedited download (1..4 bytes) or initiate of a segmented one (size bytes follow in segments).
Sdo sdo_download_expedited(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                           const std::uint8_t* bytes, std::size_t n) noexcept;
Sdo sdo_download_initiate(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                          std::uint32_t size) noexcept;
// A segment of 0..7 bytes (download request from the client, upload response from the server).
Sdo sdo_segment(std::uint8_t node, SdoCommand command, bool toggle, bool last,
                const std::uint8_t* bytes, std::size_t n) noexcept;
// The segment requests/responses that carry only the toggle bit.
Sdo sdo_toggle_only(std::uint8_t node, SdoCommand command, bool toggle) noexcept;
Sdo sdo_download_response(std::uint8_t node, std::uint16_t index, std::uint8_t subindex) noexcept;
Sdo sdo_upload_expedited(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                         const std::uint8_t* bytes, std::size_t n) noexcept;
Sdo sdo_upload_initiate(std::uint8_t node, std::uint16_t index, std::uint8_t subindex,
                        std::uint32_t size) noexcept;
Sdo sdo_abort(std::uint8_t node, bool to_server, std::uint16_t index, std::uint8_t subindex,
              std::uint32_t code) noexcept;

// The data of an expedited transfer or segment as an unsigned little-endian value (up to 4
// bytes).
std::uint32_t sdo_value(const Sdo& s) noexcept;

// CiA 301 SDO abort codes (table 22).
namespace sdo_abort_code {
inline constexpr std::uint32_t kToggleBit = 0x05030000;
inline constexpr std::uint32_t kTimeout = 0x05040000;
inline constexpr std::uint32_t kCommandSpecifier = 0x05040001;
inline constexpr std::uint32_t kBlockSize = 0x05040002;
inline constexpr std::uint32_t kSequenceNumber = 0x05040003;
inline constexpr std::uint32_t kCrc = 0x05040004;
inline constexpr std::uint32_t kOutOfMemory = 0x05040005;
inline constexpr std::uint32_t kUnsupportedAccess = 0x06010000;
inline constexpr std::uint32_t kWriteOnly = 0x06010001;
inline constexpr std::uint32_t kReadOnly = 0x06010002;
inline constexpr std::uint32_t kNoObject = 0x06020000;
inline constexpr std::uint32_t kNotMappable = 0x06040041;
inline constexpr std::uint32_t kPdoLength = 0x06040042;
inline constexpr std::uint32_t kParameterIncompatible = 0x06040043;
inline constexpr std::uint32_t kInternalIncompatible = 0x06040047;
inline constexpr std::uint32_t kHardware = 0x06060000;
inline constexpr std::uint32_t kLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kLengthTooLow = 0x06070013;
inline constexpr std::uint32_t kNoSubindex = 0x06090011;
inline constexpr std::uint32_t kInvalidValue = 0x06090030;
inline constexpr std::uint32_t kValueTooHigh = 0x06090031;
inline constexpr std::uint32_t kValueTooLow = 0x06090032;
inline constexpr std::uint32_t kMaxBelowMin = 0x06090036;
inline constexpr std::uint32_t kNoResource = 0x060A0023;
inline constexpr std::uint32_t kGeneral = 0x08000000;
inline constexpr std::uint32_t kCannotStore = 0x08000020;
inline constexpr std::uint32_t kLocalControl = 0x08000021;
inline constexpr std::uint32_t kDeviceState = 0x08000022;
inline constexpr std::uint32_t kNoDictionary = 0x08000023;
inline constexpr std::uint32_t kNoData = 0x08000024;
}  // namespace sdo_abort_code

// Every abort code of the table, in its order (for tests and diagnostics).
inline constexpr std::array<std::uint32_t, 31> kSdoAbortCodes = {
    0x05030000, 0x05040000, 0x05040001, 0x05040002, 0x05040003, 0x05040004, 0x05040005, 0x06010000,
    0x06010001, 0x06010002, 0x06020000, 0x06040041, 0x06040042, 0x06040043, 0x06040047, 0x06060000,
    0x06070010, 0x06070012, 0x06070013, 0x06090011, 0x06090030, 0x06090031, 0x06090032, 0x06090036,
    0x060A0023, 0x08000000, 0x08000020, 0x08000021, 0x08000022, 0x08000023, 0x08000024};

// The table's text for an abort code; "unknown abort code" for codes not in it.
std::string_view sdo_abort_name(std::uint32_t code) noexcept;

}  // namespace akfilc::can::canopen

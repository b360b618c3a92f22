#pragma once
// A classic CAN 2.0 frame as a plain value, independent of any transport or protocol.

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>

namespace akfilc::can {

// The clock of Frame::timestamp. SocketCAN's SO_TIMESTAMPNS stamps received frames with
// CLOCK_REALTIME, so the in-memory bus uses the same clock, and timestamps from both backends
// (and from candump logs) compare directly.
using FrameClock = std::chrono::system_clock;

struct Frame {
  static constexpr std::size_t kMaxDlc = 8;
  static constexpr std::uint32_t kStandardIdMask = 0x7FF;       // 11 bits
  static constexpr std::uint32_t kExtendedIdMask = 0x1FFFFFFF;  // 29 bits

  // Identifier (11 or 29 bits). For an error frame: the CAN_ERR_* class bits of
  // <linux/can/error.h>, with the details in data[] as the kernel reports them.
  std::uint32_t id = 0;
  bool extended = false;
  bool remote = false;  // RTR: no data, dlc is the requested length
  bool error = false;   // error frame: a report of the controller, never sent on the wire
  std::uint8_t dlc = 0;
  std::array<std::uint8_t, kMaxDlc> data{};
  // When the frame was received (kernel timestamp on SocketCAN); empty on frames being sent.
  std::optional<FrameClock::time_point> timestamp;

  // A data frame with an 11-bit identifier. Bytes beyond 8 are not representable: the caller
  // gets an invalid frame (dlc > 8) that Bus::send rejects, rather than silent truncation.
  static Frame standard(std::uint32_t id, std::initializer_list<std::uint8_t> bytes = {});
  static Frame extended_id(std::uint32_t id, std::initializer_list<std::uint8_t> bytes = {});

  // Identifier in range for its format, dlc <= 8, not both remote and error.
  [[nodiscard]] bool valid() const noexcept;

  // The frames are the same on the wire: id, format, RTR/error flags, dlc and the first dlc
  // data bytes. The timestamp and the unused bytes are not part of what was sent, so a frame
  // received back compares equal to the one that was sent.
  friend bool operator==(const Frame& a, const Frame& b) noexcept;
};

// candump/cansend text: "123#DEADBEEF", "12345678#00" (extended: 8 hex digits), "123#R" (remote,
// "123#R3" with a dlc), error frames as candump -L prints them ("20000040#0000000000000000").
std::string to_string(const Frame& frame);
// As to_string, preceded by "(seconds.micros) " when the frame has a timestamp (candump -L).
std::ostream& operator<<(std::ostream& os, const Frame& frame);

// Parses the cansend form above, or one line of a `candump -L` log ("(1700000000.123456) vcan0
// 123#11"), which gives the timestamp. std::nullopt on anything malformed.
std::optional<Frame> parse_frame(std::string_view text);

}  // namespace akfilc::can

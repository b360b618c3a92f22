#pragma once
// The SDO client of one node (CiA 301): one transfer at a time, expedited or segmented, upload
// (read) or download (write). A state machine driven by the caller: it never touches the bus,
// it returns the frame to send, and it is fed the node's SDO responses and the time. Fixed-size
// storage only, so the real-time loop may drive it.
//
// A transfer that gets no answer within `timeout` s is started again from its initiate frame,
// up to `retries` more times (a write is idempotent, a read harmless); then the client sends the
// abort "SDO protocol timed out" and fails. An abort from the server fails the transfer with its
// code. A response that breaks the protocol (wrong command, toggle bit, more data than fits)
// fails it and aborts with the code that says why. Responses naming another object are stale
// replies to an earlier attempt: ignored and counted.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include <akfilc/can/canopen.hpp>
#include <akfilc/can/frame.hpp>

namespace akfilc::drive {

struct SdoTiming {
  double timeout = 0.2;  ///< s per attempt
  int retries = 2;       ///< attempts after the first
};

enum class SdoError : std::uint8_t {
  none,
  timeout,   ///< no answer after 1 + retries attempts
  aborted,   ///< the server aborted (abort_code)
  protocol,  ///< the server's response broke the protocol; the client aborted (abort_code)
};
std::string_view to_string(SdoError e) noexcept;

class SdoClient {
 public:
  static constexpr std::size_t kMaxData = 64;  ///< bytes of one transfer (names, strings)
  enum class Status : std::uint8_t { idle, busy, done, failed };

  SdoClient() = default;
  SdoClient(std::uint8_t node, SdoTiming timing) noexcept : node_(node), timing_(timing) {}

  /// Starts a read; returns the initiate frame to send.
  can::Frame upload(std::uint16_t index, std::uint8_t subindex, double now) noexcept;
  /// Starts a write of n bytes (1..kMaxData; more are cut), expedited when n <= 4.
  can::Frame download(std::uint16_t index, std::uint8_t subindex, const std::uint8_t* data,
                      std::size_t n, double now) noexcept;
  /// A write of the low `n` (1..4) bytes of value, little-endian.
  can::Frame download_value(std::uint16_t index, std::uint8_t subindex, std::uint32_t value,
                            std::size_t n, double now) noexcept;

  /// A frame from this node's server (0x580 + node): the next frame to send, if any.
  std::optional<can::Frame> on_response(const can::canopen::Sdo& s, double now) noexcept;
  /// Time: a retry's initiate frame, or the timeout abort, when an attempt's time is up.
  std::optional<can::Frame> on_time(double now) noexcept;
  /// Forget the transfer (done, failed or in progress) without sending anything.
  void reset() noexcept { status_ = Status::idle; }

  Status status() const noexcept { return status_; }
  SdoError error() const noexcept { return error_; }
  std::uint32_t abort_code() const noexcept { return abort_code_; }
  std::uint16_t index() const noexcept { return index_; }
  std::uint8_t subindex() const noexcept { return subindex_; }
  bool uploading() const noexcept { return upload_; }
  int attempts() const noexcept { return attempts_; }
  const SdoTiming& timing() const noexcept { return timing_; }
  /// An upload's data (after done).
  const std::uint8_t* data() const noexcept { return data_.data(); }
  std::size_t size() const noexcept { return size_; }
  /// The first up to 4 bytes of the data as an unsigned little-endian value.
  std::uint32_t value() const noexcept;
  /// Responses ignored: stale, or while no transfer was in progress.
  std::uint64_t ignored() const noexcept { return ignored_; }

 private:
  void begin(std::uint16_t index, std::uint8_t subindex, bool upload) noexcept;
  enum class Step : std::uint8_t { initiate, segment };
  can::Frame initiate_frame() const noexcept;
  can::Frame next_download_segment() noexcept;
  std::optional<can::Frame> on_upload(const can::canopen::Sdo& s, double now) noexcept;
  std::optional<can::Frame> on_download(const can::canopen::Sdo& s, double now) noexcept;
  std::optional<can::Frame> take_segment(const can::canopen::Sdo& s, double now) noexcept;
  can::Frame fail(SdoError e, std::uint32_t code) noexcept;
  can::Frame sent(const can::Frame& f, double now) noexcept {
    deadline_ = now + timing_.timeout;
    return f;
  }
  bool names_this_object(const can::canopen::Sdo& s) const noexcept {
    return s.index == index_ && s.subindex == subindex_;
  }

  std::uint8_t node_ = 1;
  SdoTiming timing_;
  Status status_ = Status::idle;
  SdoError error_ = SdoError::none;
  Step step_ = Step::initiate;
  bool upload_ = true;
  bool toggle_ = false;
  std::uint16_t index_ = 0;
  std::uint8_t subindex_ = 0;
  std::uint32_t abort_code_ = 0;
  int attempts_ = 0;
  double deadline_ = 0.0;
  std::array<std::uint8_t, kMaxData> data_{};
  std::size_t size_ = 0;      ///< bytes held (upload: received so far; download: to send)
  std::size_t expected_ = 0;  ///< upload: the size the server indicated (0: not indicated)
  std::size_t sent_ = 0;      ///< download: bytes sent in segments so far
  std::uint64_t ignored_ = 0;
};

}  // namespace akfilc::drive

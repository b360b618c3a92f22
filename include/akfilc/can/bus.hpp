#pragma once
// One interface for a CAN bus, whatever carries it (SocketCAN, an in-process segment).
//
// Real-time contract: send() and receive() with a zero timeout never allocate, never block and
// never wait for a lock held by another thread for longer than a bounded copy. receive() with a
// timeout blocks in ppoll(2) only. Threads: any thread may send; one thread at a time receives
// from a given Bus object; status() may be called from any thread.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>
#include <system_error>

#include <akfilc/can/frame.hpp>

namespace akfilc::can {

// Fault confinement state of the CAN controller (ISO 11898-1), from its error frames.
enum class BusState : std::uint8_t {
  error_active,   // normal
  error_warning,  // an error counter reached 96: still error-active, a sign of trouble
  error_passive,  // an error counter reached 128: the node may no longer flag errors actively
  bus_off,        // transmit error counter passed 255: the controller no longer takes part
};
std::string_view to_string(BusState state) noexcept;

// A snapshot of a bus endpoint's counters and state.
struct BusStatus {
  BusState state = BusState::error_active;
  std::uint8_t tx_error_counter = 0;  // last values the controller reported (CAN_ERR_CNT)
  std::uint8_t rx_error_counter = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_received = 0;  // data/remote frames handed to the caller
  std::uint64_t send_failures = 0;    // send() calls that returned an error
  std::uint64_t rx_dropped = 0;       // lost before the caller read them (socket/queue full)
  std::uint64_t rx_overruns = 0;      // controller receive overflows (CAN_ERR_CRTL_RX_OVERFLOW)
  std::uint64_t tx_overruns = 0;      // controller transmit overflows (CAN_ERR_CRTL_TX_OVERFLOW)
  std::uint64_t error_frames = 0;     // error frames received, of any class
  std::uint64_t bus_off_events = 0;
  std::uint64_t bus_errors = 0;  // protocol, ACK, transceiver, lost arbitration, tx timeouts
};

// Kernel-style acceptance filter: a frame passes when (frame.id & mask) == (id & mask) and its
// format (standard/extended) is the filter's. An empty filter list accepts every frame.
struct Filter {
  std::uint32_t id = 0;
  std::uint32_t mask = Frame::kStandardIdMask;
  bool extended = false;

  static constexpr Filter exact(std::uint32_t id) noexcept { return {id, Frame::kStandardIdMask}; }
  [[nodiscard]] constexpr bool matches(const Frame& f) const noexcept {
    return f.extended == extended && (f.id & mask) == (id & mask);
  }
};

class Bus {
 public:
  Bus() = default;
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;
  virtual ~Bus() = default;

  // Queues the frame for transmission without blocking. Errors: invalid_argument (frame not
  // valid()), resource_unavailable_try_again (transmit queue full: try again next cycle),
  // network_down (interface down or bus-off), or the system error of the transport.
  virtual std::error_code send(const Frame& frame) noexcept = 0;

  // Waits up to timeout (zero: do not wait) for a frame and stores it in frame. Error frames
  // update status() and are returned only when the backend was asked to deliver them.
  // Errors: timed_out when no frame came in time, or the system error of the transport.
  virtual std::error_code receive(Frame& frame, std::chrono::nanoseconds timeout) noexcept = 0;

  // Readable (POLLIN) while a frame or an error report is waiting: for a poll/epoll loop that
  // serves several buses or timers. (An error report that is not delivered is consumed by
  // receive(), which then goes on waiting for a frame.)
  [[nodiscard]] virtual int fd() const noexcept = 0;

  [[nodiscard]] virtual BusStatus status() const noexcept = 0;

  // receive() for callers that need not tell a timeout from an error.
  std::optional<Frame> try_receive(std::chrono::nanoseconds timeout) noexcept {
    Frame f;
    if (receive(f, timeout)) {
      return std::nullopt;
    }
    return f;
  }
};

namespace detail {

/// Waits until `fd` is readable or `deadline` passes (ppoll; EINTR counts as "try again").
/// Returns {} to retry the read, errc::timed_out at the deadline, or the errno of a failure.
std::error_code wait_readable(int fd, std::chrono::steady_clock::time_point deadline) noexcept;

// The counters behind BusStatus, shared by the backends. Atomics with relaxed ordering: each
// counter is written by the endpoint's own thread (or, for rx_dropped on the in-memory bus, by
// a sender under the bus lock) and read by status() from anywhere; no counter orders others.
class StatusCounters {
 public:
  void count_sent() noexcept { bump(frames_sent_); }
  void count_received() noexcept { bump(frames_received_); }
  void count_send_failure() noexcept { bump(send_failures_); }
  void count_rx_dropped(std::uint64_t n = 1) noexcept {
    rx_dropped_.fetch_add(n, std::memory_order_relaxed);
  }
  // SocketCAN reports a running total of drops (SO_RXQ_OVFL) rather than increments.
  void set_rx_dropped(std::uint64_t total) noexcept {
    rx_dropped_.store(total, std::memory_order_relaxed);
  }
  // Decodes an error frame (class bits in id, details in data as in <linux/can/error.h>) into
  // the state and counters.
  void apply_error_frame(const Frame& frame) noexcept;
  [[nodiscard]] BusStatus snapshot() const noexcept;

 private:
  static void bump(std::atomic<std::uint64_t>& c) noexcept {
    c.fetch_add(1, std::memory_order_relaxed);
  }
  std::atomic<BusState> state_{BusState::error_active};
  std::atomic<std::uint8_t> tx_error_counter_{0};
  std::atomic<std::uint8_t> rx_error_counter_{0};
  std::atomic<std::uint64_t> frames_sent_{0};
  std::atomic<std::uint64_t> frames_received_{0};
  std::atomic<std::uint64_t> send_failures_{0};
  std::atomic<std::uint64_t> rx_dropped_{0};
  std::atomic<std::uint64_t> rx_overruns_{0};
  std::atomic<std::uint64_t> tx_overruns_{0};
  std::atomic<std::uint64_t> error_frames_{0};
  std::atomic<std::uint64_t> bus_off_events_{0};
  std::atomic<std::uint64_t> bus_errors_{0};
};

}  // namespace detail

// Error-frame constants of <linux/can/error.h>, repeated here so that code which builds or
// checks error frames (the in-memory bus, tests, a drive simulator) needs no Linux header.
namespace error_class {
// The classes that only count as bus errors (BusStatus::bus_errors), with no change of state.
inline constexpr std::uint32_t kTxTimeout = 0x001, kLostArbitration = 0x002, kProtocol = 0x008,
                               kTransceiver = 0x010, kAck = 0x020, kBusError = 0x080;
inline constexpr std::uint32_t kController = 0x004;  // details in data[1]
inline constexpr std::uint32_t kBusOff = 0x040, kRestarted = 0x100;
inline constexpr std::uint32_t kCounters = 0x200;  // tx counter in data[6], rx in data[7]
}  // namespace error_class
namespace controller_error {  // data[1] of a kController error frame, receive and transmit side
inline constexpr std::uint8_t kRxOverflow = 0x01, kTxOverflow = 0x02;
inline constexpr std::uint8_t kRxWarning = 0x04, kTxWarning = 0x08;
inline constexpr std::uint8_t kRxPassive = 0x10, kTxPassive = 0x20;
inline constexpr std::uint8_t kActive = 0x40;  // back to error-active
}  // namespace controller_error

}  // namespace akfilc::can

#include <cerrno>
#include <ctime>
#include <poll.h>
#include <utility>

#include <akfilc/can/bus.hpp>

namespace akfilc::can {

std::string_view to_string(BusState state) noexcept {
  switch (state) {
    case BusState::error_active:
      return "error-active";
    case BusState::error_warning:
      return "error-warning";
    case BusState::error_passive:
      return "error-passive";
    case BusState::bus_off:
      return "bus-off";
  }
  return "unknown";
}

namespace detail {

void StatusCounters::apply_error_frame(const Frame& frame) noexcept {
  bump(error_frames_);
  const std::uint32_t cls = frame.id;
  constexpr std::uint32_t kBusErrorClasses =
      error_class::kTxTimeout | error_class::kLostArbitration | error_class::kProtocol |
      error_class::kTransceiver | error_class::kAck | error_class::kBusError;
  if (cls & kBusErrorClasses) {
    bump(bus_errors_);
  }

  if ((cls & error_class::kController) && frame.dlc >= 2) {
    const std::uint8_t d = frame.data[1];
    if (d & controller_error::kRxOverflow) {
      bump(rx_overruns_);
    }
    if (d & controller_error::kTxOverflow) {
      bump(tx_overruns_);
    }
    // The kernel reports the new state of each direction; the node's state is the worse one.
    if (d & (controller_error::kRxPassive | controller_error::kTxPassive)) {
      state_.store(BusState::error_passive, std::memory_order_relaxed);
    } else if (d & (controller_error::kRxWarning | controller_error::kTxWarning)) {
      state_.store(BusState::error_warning, std::memory_order_relaxed);
    } else if (d & controller_error::kActive) {
      state_.store(BusState::error_active, std::memory_order_relaxed);
    }
  }
  if ((cls & error_class::kCounters) && frame.dlc >= 8) {
    tx_error_counter_.store(frame.data[6], std::memory_order_relaxed);
    rx_error_counter_.store(frame.data[7], std::memory_order_relaxed);
  }
  if (cls & error_class::kBusOff) {
    state_.store(BusState::bus_off, std::memory_order_relaxed);
    bump(bus_off_events_);
  } else if (cls & error_class::kRestarted) {
    state_.store(BusState::error_active, std::memory_order_relaxed);
  }
}

BusStatus StatusCounters::snapshot() const noexcept {
  // Each event counter and the field it is read into, in BusStatus's order.
  using Counter = std::atomic<std::uint64_t> StatusCounters::*;
  static constexpr std::pair<Counter, std::uint64_t BusStatus::*> kCounters[] = {
      {&StatusCounters::frames_sent_, &BusStatus::frames_sent},
      {&StatusCounters::frames_received_, &BusStatus::frames_received},
      {&StatusCounters::send_failures_, &BusStatus::send_failures},
      {&StatusCounters::rx_dropped_, &BusStatus::rx_dropped},
      {&StatusCounters::rx_overruns_, &BusStatus::rx_overruns},
      {&StatusCounters::tx_overruns_, &BusStatus::tx_overruns},
      {&StatusCounters::error_frames_, &BusStatus::error_frames},
      {&StatusCounters::bus_off_events_, &BusStatus::bus_off_events},
      {&StatusCounters::bus_errors_, &BusStatus::bus_errors}};
  constexpr auto r = std::memory_order_relaxed;
  BusStatus s;
  s.state = state_.load(r);
  s.tx_error_counter = tx_error_counter_.load(r);
  s.rx_error_counter = rx_error_counter_.load(r);
  for (const auto& [from, to] : kCounters) s.*to = (this->*from).load(r);
  return s;
}

}  // namespace detail
std::error_code detail::wait_readable(int fd,
                                      std::chrono::steady_clock::time_point deadline) noexcept {
  const auto left = deadline - std::chrono::steady_clock::now();
  if (left <= std::chrono::nanoseconds::zero()) {
    return std::make_error_code(std::errc::timed_out);
  }
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  pollfd p{fd, POLLIN, 0};
  if (::ppoll(&p, 1, &ts, nullptr) < 0 && errno != EINTR) {
    return {errno, std::system_category()};
  }
  return {};
}

}  // namespace akfilc::can

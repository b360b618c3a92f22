#include <array>
#include <bit>
#include <cerrno>
#include <poll.h>
#include <stdexcept>
#include <sys/eventfd.h>
#include <thread>
#include <time.h>
#include <unistd.h>

#include <akfilc/can/in_memory_bus.hpp>

namespace akfilc::can {

namespace {

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

std::error_code last_error() noexcept {
  return {errno, std::system_category()};
}

}  // namespace

namespace detail {

struct Segment {
  explicit Segment(std::size_t capacity) : queue_capacity(capacity) {}

  void lock() noexcept {
    // Spin briefly (the holder copies a few frames), then sleep: if the holder was preempted,
    // spinning on would only keep it from running on this core. Not sched_yield(): under
    // SCHED_FIFO it only lets threads of the spinner's own priority run, and the holder is
    // usually of a lower one (the drive thread below the loop).
    int spins = 0;
    while (busy.test_and_set(std::memory_order_acquire)) {
      while (busy.test(std::memory_order_relaxed)) {
        if (++spins < 200) {
          cpu_relax();
        } else {
          const timespec nap{0, 20000};
          nanosleep(&nap, nullptr);
          spins = 0;
        }
      }
    }
  }
  void unlock() noexcept { busy.clear(std::memory_order_release); }

  const std::size_t queue_capacity;
  std::atomic_flag busy;  // clear on construction (C++20)
  std::array<InMemoryEndpoint*, InMemoryBus::kMaxEndpoints> endpoints{};
};

struct SegmentLock {
  explicit SegmentLock(Segment& s) noexcept : segment(s) { segment.lock(); }
  ~SegmentLock() { segment.unlock(); }
  SegmentLock(const SegmentLock&) = delete;
  SegmentLock& operator=(const SegmentLock&) = delete;
  Segment& segment;
};

}  // namespace detail

InMemoryBus::InMemoryBus(std::size_t queue_capacity)
    : segment_(std::make_shared<detail::Segment>(
          std::bit_ceil(std::max<std::size_t>(queue_capacity, 1)))) {}

InMemoryBus::~InMemoryBus() = default;

std::unique_ptr<InMemoryEndpoint> InMemoryBus::connect(InMemoryEndpointOptions options) {
  std::unique_ptr<InMemoryEndpoint> ep(
      new InMemoryEndpoint(segment_, std::move(options), segment_->queue_capacity));
  {
    detail::SegmentLock guard(*segment_);
    for (auto& slot : segment_->endpoints) {
      if (slot == nullptr) {
        slot = ep.get();
        return ep;
      }
    }
  }
  // Thrown outside the lock: ep's destructor takes it (and finds no slot of its own).
  throw std::length_error("InMemoryBus: more than kMaxEndpoints endpoints");
}

InMemoryEndpoint::InMemoryEndpoint(std::shared_ptr<detail::Segment> segment,
                                   InMemoryEndpointOptions options, std::size_t capacity)
    : segment_(std::move(segment)),
      options_(std::move(options)),
      ring_(capacity),
      mask_(capacity - 1) {
  // EFD_SEMAPHORE: each read takes one unit, so the count is the number of frames in the ring
  // and the descriptor stays readable exactly while frames are waiting.
  event_fd_ = ::eventfd(0, EFD_SEMAPHORE | EFD_NONBLOCK | EFD_CLOEXEC);
  if (event_fd_ < 0) {
    throw std::system_error(last_error(), "InMemoryBus: eventfd");
  }
}

InMemoryEndpoint::~InMemoryEndpoint() {
  {
    detail::SegmentLock guard(*segment_);
    for (auto& slot : segment_->endpoints) {
      if (slot == this) {
        slot = nullptr;
      }
    }
  }
  ::close(event_fd_);
}

bool InMemoryEndpoint::accepts(const Frame& frame) const noexcept {
  if (options_.filters.empty()) {
    return true;
  }
  for (const auto& f : options_.filters) {
    if (f.matches(frame)) {
      return true;
    }
  }
  return false;
}

void InMemoryEndpoint::deliver(const Frame& frame) noexcept {
  if (frame.error) {
    // The controller's report updates the state at once; the frame itself is queued only for
    // an endpoint that asked for error frames.
    counters_.apply_error_frame(frame);
    if (!options_.deliver_error_frames) {
      return;
    }
  } else if (!accepts(frame)) {
    return;
  }
  // Single producer: only the lock holder writes head_, so a relaxed load of it is current.
  const std::size_t head = head_.load(std::memory_order_relaxed);
  if (head - tail_.load(std::memory_order_acquire) >= ring_.size()) {
    counters_.count_rx_dropped();
    return;
  }
  ring_[head & mask_] = frame;
  head_.store(head + 1, std::memory_order_release);
  const std::uint64_t one = 1;
  // Cannot block (EFD_NONBLOCK) and cannot overflow (at most ring_.size() units pending).
  [[maybe_unused]] const auto n = ::write(event_fd_, &one, sizeof one);
}

std::error_code InMemoryEndpoint::send(const Frame& frame) noexcept {
  if (!frame.valid()) {
    counters_.count_send_failure();
    return std::make_error_code(std::errc::invalid_argument);
  }
  Frame stamped = frame;
  stamped.timestamp = FrameClock::now();  // "on the wire" now: every receiver sees this time
  {
    detail::SegmentLock guard(*segment_);
    for (InMemoryEndpoint* ep : segment_->endpoints) {
      if (ep != nullptr && ep != this) {
        ep->deliver(stamped);
      }
    }
  }
  counters_.count_sent();
  return {};
}

std::error_code InMemoryEndpoint::receive(Frame& frame, std::chrono::nanoseconds timeout) noexcept {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    std::uint64_t unit = 0;
    const auto n = ::read(event_fd_, &unit, sizeof unit);
    if (n == static_cast<ssize_t>(sizeof unit)) {
      // The unit was written after head_ was published; the eventfd's own locking makes it
      // visible in practice, and the loop makes it certain without relying on the kernel.
      const std::size_t tail = tail_.load(std::memory_order_relaxed);
      while (head_.load(std::memory_order_acquire) == tail) {
        cpu_relax();
      }
      frame = ring_[tail & mask_];
      tail_.store(tail + 1, std::memory_order_release);
      if (!frame.error) {
        counters_.count_received();
      }
      return {};
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    if (n < 0 && errno != EAGAIN) {
      return last_error();
    }

    if (const std::error_code ec = detail::wait_readable(event_fd_, deadline)) {
      return ec;
    }
  }
}

}  // namespace akfilc::can

#pragma once
// The simulated drives in lockstep with the master, for tests about learning: every SYNC the
// master sends returns only once the drive thread has taken it (so its replies are already in the
// master's queue), and no reply can miss its tick because a thread was descheduled. The drives
// still run on their own thread, with their own faults (frame loss, delays, glitches), so that
// what a test injects is exactly what the master sees, whatever the machine's load.

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <poll.h>
#include <sys/eventfd.h>
#include <system_error>
#include <thread>
#include <time.h>
#include <unistd.h>

#include <akfilc/can/bus.hpp>
#include <akfilc/can/canopen.hpp>
#include <akfilc/drive/can_master.hpp>
#include <akfilc/runtime/realtime.hpp>
#include <akfilc/simulation/drive_sim.hpp>

namespace akfilc::test {

inline bool is_sync(const can::Frame& f) {
  return !f.error && !f.extended && f.id == can::canopen::kSyncId;
}

/// DriveSimulator::run on a thread of its own, counting the SYNCs it has taken.
class DriveThread {
 public:
  DriveThread() : taken_fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
    if (taken_fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
  }
  DriveThread(const DriveThread&) = delete;
  DriveThread& operator=(const DriveThread&) = delete;
  ~DriveThread() {
    stop();
    ::close(taken_fd_);
  }

  /// priority > 0: SCHED_FIFO at that priority, where permitted.
  void start(drive::DriveSimulator& sim, can::Bus& bus, int priority) {
    stop();
    stop_ = false;
    alive_.store(true, std::memory_order_release);
    thread_ = std::thread([this, &sim, &bus, priority] {
      if (priority > 0) runtime::apply_realtime({priority, -1, false});
      run(sim, bus);
    });
  }
  /// The drives die: nothing more from them, and no SYNC waits for them any longer.
  void stop() {
    alive_.store(false, std::memory_order_release);
    signal();  // a SYNC waiting for the drives returns now
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  bool alive() const { return alive_.load(std::memory_order_acquire); }
  std::uint64_t syncs_taken() const { return syncs_taken_.load(std::memory_order_acquire); }
  /// Readable once a SYNC was taken or the drives died since it was last read (an eventfd).
  int taken_fd() const { return taken_fd_; }

 private:
  // DriveSimulator::run, plus the count of SYNCs taken (published after their replies were sent).
  void run(drive::DriveSimulator& sim, can::Bus& bus) {
    const auto now = [] { return drive::monotonic_seconds(); };
    sim.boot(bus, now());
    while (!stop_) {
      const double wait = sim.next_deadline() - now();
      pollfd p{bus.fd(), POLLIN, 0};
      const int timeout_ms = wait <= 0.0 ? 0 : static_cast<int>(std::min(wait, 0.05) * 1e3) + 1;
      ::poll(&p, 1, timeout_ms);
      can::Frame f;
      while (!bus.receive(f, std::chrono::nanoseconds(0))) {
        // Counted as the drives decode them: a malformed frame with the SYNC's COB-ID is no SYNC.
        const std::uint64_t before = sim.stats().syncs;
        sim.on_frame(f, bus, now());
        const std::uint64_t taken = sim.stats().syncs - before;
        if (taken > 0) {
          syncs_taken_.fetch_add(taken, std::memory_order_release);
          signal();
        }
      }
      sim.on_time(bus, now());
    }
  }

  void signal() const {
    const std::uint64_t one = 1;
    (void)!::write(taken_fd_, &one, sizeof one);
  }
  std::thread thread_;
  const int taken_fd_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> alive_{false};
  std::atomic<std::uint64_t> syncs_taken_{0};
};

/// The master's bus: a SYNC returns once `drives` have taken it (or have died, or `max_wait`
/// passed, which is counted). Waits blocked on the drives' eventfd, never by polling: the drive
/// thread may be of lower priority on the same core, and a waiter that wakes every few
/// microseconds starves it, and under load trips the kernel's real-time throttling. Allocates
/// nothing and locks nothing, as the loop's own bus.
class LockstepBus final : public can::Bus {
 public:
  LockstepBus(can::Bus& inner, const DriveThread& drives, std::chrono::nanoseconds max_wait)
      : inner_(inner), drives_(drives), max_wait_(max_wait) {}

  std::error_code send(const can::Frame& frame) noexcept override {
    const std::uint64_t before = drives_.syncs_taken();
    const std::error_code ec = inner_.send(frame);
    if (ec || !is_sync(frame) || !drives_.alive()) return ec;
    const auto deadline = std::chrono::steady_clock::now() + max_wait_;
    while (drives_.syncs_taken() == before && drives_.alive()) {
      const auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::nanoseconds(0)) {
        timeouts_.fetch_add(1, std::memory_order_relaxed);
        break;
      }
      // The count, not the wakeup, is what counts: a wakeup left from an earlier SYNC only
      // makes the loop look again.
      const timespec ts =
          runtime::from_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(left).count());
      pollfd p{drives_.taken_fd(), POLLIN, 0};
      if (::ppoll(&p, 1, &ts, nullptr) > 0) {
        std::uint64_t n = 0;
        (void)!::read(drives_.taken_fd(), &n, sizeof n);
      }
    }
    return ec;
  }
  std::error_code receive(can::Frame& frame, std::chrono::nanoseconds timeout) noexcept override {
    return inner_.receive(frame, timeout);
  }
  [[nodiscard]] int fd() const noexcept override { return inner_.fd(); }
  [[nodiscard]] can::BusStatus status() const noexcept override { return inner_.status(); }
  /// SYNCs the drives had not taken within max_wait although alive.
  std::uint64_t timeouts() const { return timeouts_.load(std::memory_order_relaxed); }

 private:
  can::Bus& inner_;
  const DriveThread& drives_;
  const std::chrono::nanoseconds max_wait_;
  std::atomic<std::uint64_t> timeouts_{0};
};

}  // namespace akfilc::test

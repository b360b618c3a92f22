#pragma once
// A CAN bus segment inside one process: every endpoint sees the frames of every other endpoint,
// in one order common to all of them, as on a wire. For unit tests, and for running the whole
// system in one process on machines without CAN.
//
// Concurrency. Each endpoint owns a bounded single-producer/single-consumer ring of frames and
// an eventfd (EFD_SEMAPHORE) that counts the frames in it. A sender takes the segment's
// spinlock, copies the frame into each other endpoint's ring and bumps its eventfd, and lets go.
// Why a spinlock and not one lock-free ring per pair of endpoints: a wire puts one frame at a
// time on the bus, so every node sees the same order, and a logger or third node seeing a reply
// before the request that caused it would not be a CAN bus; per-pair rings cannot give that
// order, a lock serialising the senders can. The lock is held for a bounded time (a 32-byte
// copy and one non-blocking eventfd write per other endpoint, no allocation, no blocking call),
// so a real-time sender waits at most that long for another sender. Receivers never take it:
// they are the single consumer of their own ring and need only its acquire/release indices.
// Mutexes are avoided because a mutex can put the real-time thread to sleep behind a thread
// the scheduler has parked. The rare case of the holder being preempted is handled by the
// spinner: after a short spin it sleeps 20 us, which lets a lower-priority holder run on its
// core (sched_yield() would not: under SCHED_FIFO it hands the core only to threads of the same
// priority).
// Endpoints join and leave under the same lock (not a real-time operation: connect() allocates
// the ring).

#include <atomic>
#include <cstddef>
#include <memory>
#include <vector>

#include <akfilc/can/bus.hpp>

namespace akfilc::can {

namespace detail {
struct Segment;
}

class InMemoryEndpoint;

struct InMemoryEndpointOptions {
  std::vector<Filter> filters;        // empty: every frame
  bool deliver_error_frames = false;  // else error frames only update status()
};

class InMemoryBus {
 public:
  // At most this many endpoints at a time (the senders' fan-out is a fixed array).
  static constexpr std::size_t kMaxEndpoints = 16;

  // queue_capacity: frames an endpoint can hold unread before further frames to it are dropped
  // and counted in its BusStatus::rx_dropped (rounded up to a power of two).
  explicit InMemoryBus(std::size_t queue_capacity = 256);
  ~InMemoryBus();
  InMemoryBus(const InMemoryBus&) = delete;
  InMemoryBus& operator=(const InMemoryBus&) = delete;

  // A new node on the segment. It receives the frames sent after it joined. The endpoint keeps
  // the segment alive, so it may outlive this object. Throws std::length_error when
  // kMaxEndpoints are connected, std::system_error when no eventfd can be had.
  std::unique_ptr<InMemoryEndpoint> connect(InMemoryEndpointOptions options = {});

 private:
  std::shared_ptr<detail::Segment> segment_;
};

class InMemoryEndpoint final : public Bus {
 public:
  ~InMemoryEndpoint() override;

  // Delivers to every other endpoint whose filters accept the frame (error frames: to all, as
  // vcan does). A full receiving queue drops the frame for that endpoint only and counts it
  // there; the sender is not told, as on CAN, where one acknowledging node suffices.
  std::error_code send(const Frame& frame) noexcept override;
  std::error_code receive(Frame& frame, std::chrono::nanoseconds timeout) noexcept override;
  [[nodiscard]] int fd() const noexcept override { return event_fd_; }
  [[nodiscard]] BusStatus status() const noexcept override { return counters_.snapshot(); }

 private:
  friend class InMemoryBus;
  friend struct detail::Segment;
  InMemoryEndpoint(std::shared_ptr<detail::Segment> segment, InMemoryEndpointOptions options,
                   std::size_t capacity);
  // Called by a sender holding the segment lock.
  void deliver(const Frame& frame) noexcept;
  [[nodiscard]] bool accepts(const Frame& frame) const noexcept;

  std::shared_ptr<detail::Segment> segment_;
  InMemoryEndpointOptions options_;
  std::vector<Frame> ring_;
  std::size_t mask_;
  // head_: next slot the (lock-holding) producer writes; tail_: next slot the owner reads.
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  int event_fd_ = -1;
  detail::StatusCounters counters_;
};

}  // namespace akfilc::can

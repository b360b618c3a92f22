#pragma once
// akf-ilcd under systemd (Type=notify, WatchdogSec=): the readiness, status and watchdog protocol.
//
// The protocol (sd_notify(3)): systemd passes the service a datagram socket in NOTIFY_SOCKET and,
// when the unit has WatchdogSec=, the interval in WATCHDOG_USEC (and WATCHDOG_PID, the process it
// is meant for). The service sends newline-separated assignments on that socket:
//
//   READY=1      start-up is complete: `systemctl start` returns, units ordered After= it start,
//                and systemd's watchdog timer starts (it runs only from READY until the service
//                stops: in systemd's START_POST, RUNNING and RELOAD states)
//   STATUS=...   one line shown by `systemctl status` (the latest one wins)
//   WATCHDOG=1   "still alive": without one for WatchdogSec, systemd kills the service with
//                SIGABRT and Restart=on-failure brings it back, resuming from the persisted state
//   STOPPING=1   a stop has begun: systemd treats the service as deactivating (TimeoutStopSec
//                applies; the watchdog no longer does)
//
// The messages are written by libsystemd's sd_notify() and the interval read by
// sd_watchdog_enabled(), not by hand: they handle abstract sockets, credentials and the
// WATCHDOG_PID check. Without NOTIFY_SOCKET (a terminal, a test, another supervisor) every call
// is a no-op.
//
// Why a gate in front of WATCHDOG=1: a ping from the main thread only proves that the main
// thread runs. What must be alive is the 100 Hz loop thread, which never blocks or calls into
// libsystemd itself (it must not: the loop does no I/O). So the main thread, which wakes every
// 100 ms anyway, pings only when the loop's cycle counter (Controller::cycles()) has advanced
// since the previous ping. A stalled loop (a deadlock, a driver hang, a priority inversion)
// stops the pings, and systemd restarts the service within WatchdogSec to 1.5 WatchdogSec.

#include <chrono>
#include <cstdint>
#include <string>

namespace akfilc::service {

/// Decides when a WATCHDOG=1 is due: at most every half interval (systemd's own advice, so that
/// one late wake-up of the main thread does not cost a restart), and only if the loop's cycle
/// counter advanced since the previous ping. Pure logic on an injected clock: no I/O.
class WatchdogGate {
 public:
  using Clock = std::chrono::steady_clock;

  /// `interval`: WatchdogSec (WATCHDOG_USEC). Zero or less: the watchdog is off, never due.
  explicit WatchdogGate(std::chrono::microseconds interval) noexcept;

  /// Starts watching at READY: the first ping is due half an interval after `now`, provided the
  /// counter has moved past `cycles` by then.
  void arm(std::uint64_t cycles, Clock::time_point now) noexcept;
  /// At STOPPING: no more pings (systemd's watchdog is off while the service stops).
  void disarm() noexcept { armed_ = false; }

  /// True when a WATCHDOG=1 is to be sent now; the caller sends it, and the gate counts it as
  /// sent (the next one is due half an interval later, with the counter past today's value).
  /// False while disarmed, before half an interval has passed, or while the counter stands
  /// still; a counter that moves again after a stall is pinged for at once.
  bool due(std::uint64_t cycles, Clock::time_point now) noexcept;

  bool armed() const noexcept { return armed_; }
  std::chrono::microseconds interval() const noexcept { return interval_; }
  /// The shortest spacing of two pings: half the interval.
  std::chrono::microseconds spacing() const noexcept { return interval_ / 2; }

 private:
  std::chrono::microseconds interval_;
  bool armed_ = false;
  std::uint64_t last_cycles_ = 0;
  Clock::time_point last_ping_{};
};

/// The daemon's side of sd_notify: READY, STATUS, the gated WATCHDOG and STOPPING. Each call
/// returns sd_notify's result: > 0 sent, 0 nothing to do (no NOTIFY_SOCKET, not due, already
/// sent), < 0 a negative errno (the socket is gone or refuses; the daemon runs on regardless).
class ServiceNotifier {
 public:
  using Clock = WatchdogGate::Clock;

  /// Reads NOTIFY_SOCKET and, through sd_watchdog_enabled(), WATCHDOG_USEC and WATCHDOG_PID,
  /// as systemd set them for this process. The environment is left as it is (the messages go to
  /// the same socket for the whole run).
  ServiceNotifier();

  /// NOTIFY_SOCKET is set: messages are sent.
  bool enabled() const noexcept { return enabled_; }
  /// The watchdog interval systemd asked for; zero when there is none (or it is meant for
  /// another process).
  std::chrono::microseconds watchdog_interval() const noexcept { return gate_.interval(); }
  /// WATCHDOG=1 messages sent so far.
  std::uint64_t pings() const noexcept { return pings_; }

  /// READY=1, once; arms the watchdog gate with the loop's current cycle counter.
  int ready(std::uint64_t cycles, Clock::time_point now = Clock::now());
  /// STATUS=<text>; line breaks become spaces (a line break would end the assignment, and the
  /// rest would be read as another one).
  int status(const std::string& text);
  /// WATCHDOG=1 if the gate says it is due (see WatchdogGate::due).
  int poll(std::uint64_t cycles, Clock::time_point now = Clock::now());
  /// STOPPING=1, once; disarms the gate.
  int stopping();

 private:
  int send(const char* message) noexcept;

  bool enabled_ = false;
  bool ready_sent_ = false;
  bool stopping_sent_ = false;
  std::uint64_t pings_ = 0;
  WatchdogGate gate_;
};

}  // namespace akfilc::service

#include "akfilc/service/notifier.hpp"

#include <cstdlib>
#include <systemd/sd-daemon.h>

namespace akfilc::service {

namespace {

std::chrono::microseconds watchdog_from_environment() {
  std::uint64_t usec = 0;
  // > 0: the watchdog is on for this very process (WATCHDOG_PID, if set, is ours); 0: off;
  // < 0: WATCHDOG_USEC or WATCHDOG_PID unparsable, which is treated as off as well.
  if (sd_watchdog_enabled(0, &usec) <= 0) return std::chrono::microseconds(0);
  return std::chrono::microseconds(static_cast<std::chrono::microseconds::rep>(usec));
}

}  // namespace

WatchdogGate::WatchdogGate(std::chrono::microseconds interval) noexcept : interval_(interval) {}

void WatchdogGate::arm(std::uint64_t cycles, Clock::time_point now) noexcept {
  if (interval_.count() <= 0) return;
  armed_ = true;
  last_cycles_ = cycles;
  last_ping_ = now;
}

bool WatchdogGate::due(std::uint64_t cycles, Clock::time_point now) noexcept {
  if (!armed_ || now - last_ping_ < spacing()) return false;
  // Progress is measured against the previous ping, not the previous call: a loop that made one
  // cycle since the last ping is alive, however often the main thread asked in between.
  if (cycles <= last_cycles_) return false;
  last_cycles_ = cycles;
  last_ping_ = now;
  return true;
}

ServiceNotifier::ServiceNotifier()
    : gate_(std::getenv("NOTIFY_SOCKET") != nullptr ? watchdog_from_environment()
                                                    : std::chrono::microseconds(0)) {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && socket[0] != '\0';
}

int ServiceNotifier::send(const char* message) noexcept {
  if (!enabled_) return 0;
  // unset_environment = 0: NOTIFY_SOCKET stays, the daemon sends for the whole run.
  return sd_notify(0, message);
}

int ServiceNotifier::ready(std::uint64_t cycles, Clock::time_point now) {
  if (ready_sent_ || stopping_sent_) return 0;
  ready_sent_ = true;
  gate_.arm(cycles, now);
  return send("READY=1");
}

int ServiceNotifier::status(const std::string& text) {
  if (!enabled_) return 0;
  std::string message = "STATUS=" + text;
  for (char& c : message) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return send(message.c_str());
}

int ServiceNotifier::poll(std::uint64_t cycles, Clock::time_point now) {
  if (!enabled_ || !gate_.due(cycles, now)) return 0;
  const int r = send("WATCHDOG=1");
  if (r > 0) ++pings_;
  return r;
}

int ServiceNotifier::stopping() {
  if (stopping_sent_) return 0;
  stopping_sent_ = true;
  gate_.disarm();
  return send("STOPPING=1");
}

}  // namespace akfilc::service

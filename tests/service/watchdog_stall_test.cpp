// The watchdog end to end in-process: the real Controller on the simulated drives, the real
// ServiceNotifier sending to a test-bound NOTIFY_SOCKET, polled the way akf-ilcd's main thread
// polls it. A loop hook stalls the loop thread for 1.5 s at the start of trial 2 (as a
// deadlock or a driver hang would): no WATCHDOG=1 may arrive during the stall beyond the one
// that may still cover the cycles just before it, and the pings resume once the loop does.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../daemon/daemon_harness.hpp"
#include "notify_socket.hpp"
#include <akfilc/service/notifier.hpp>

using namespace akfilc;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

constexpr auto kStall = 1500ms;
constexpr int kStallAtStart = 3;  // the third trial_started: trial 2

std::atomic<int> g_starts{0};
std::atomic<Clock::rep> g_stall_from{0};
std::atomic<Clock::rep> g_stall_to{0};

void stall_one_trial() {  // on the loop thread
  if (g_starts.fetch_add(1) + 1 != kStallAtStart) return;
  g_stall_from = Clock::now().time_since_epoch().count();
  std::this_thread::sleep_for(kStall);
  g_stall_to = Clock::now().time_since_epoch().count();
}

Clock::time_point at(const std::atomic<Clock::rep>& t) {
  return Clock::time_point(Clock::duration(t.load()));
}

// The stall is real: the loop's counter did not move inside it (50 ms margins either side).
void expect_the_loop_stood_still(
    const std::vector<std::pair<Clock::time_point, std::uint64_t>>& counter,
    Clock::time_point stall_from, Clock::time_point stall_to) {
  std::uint64_t inside_min = UINT64_MAX, inside_max = 0;
  for (const auto& [t, c] : counter) {
    if (t > stall_from + 50ms && t < stall_to - 50ms) {
      inside_min = std::min(inside_min, c);
      inside_max = std::max(inside_max, c);
    }
  }
  ASSERT_NE(inside_min, UINT64_MAX);
  EXPECT_EQ(inside_min, inside_max) << "the loop ran during the stall";
}

struct Pings {
  int before = 0, during = 0, late_in_stall = 0, after = 0;
  Clock::time_point first_after{};
};

// The pings before, during and after the stall.
Pings pings_around(const std::vector<test::NotifySocket::Message>& pings,
                   Clock::time_point stall_from, Clock::time_point stall_to) {
  Pings n;
  for (const auto& p : pings) {
    if (p.at <= stall_from) {
      ++n.before;
    } else if (p.at < stall_to) {
      ++n.during;
      // One ping may still come for the cycles between the previous ping and the stall, and
      // it is due at most half an interval (100 ms) after the previous one; 100 ms more for the
      // poll period and the delivery to the reader thread on a busy machine.
      if (p.at > stall_from + 200ms) ++n.late_in_stall;
    } else {
      if (n.after++ == 0) n.first_after = p.at;
    }
  }
  return n;
}

}  // namespace

TEST(ServiceWatchdog, AStalledLoopGetsNoPingsAndThePingsResumeAfterIt) {
  test::NotifySocket sock;
  test::NotifyEnvironment env(sock.path(), 200000);  // WatchdogSec=200ms: pings >= 100 ms apart
  service::ServiceNotifier notifier;
  ASSERT_EQ(notifier.watchdog_interval(), 200ms);

  daemon::LoopHooks hooks;
  hooks.trial_started = &stall_one_trial;
  const int trials = 7;
  test::Harness h(test::fast_config(test::fresh_dir("service_stall"), trials), nullptr, hooks);

  // akf-ilcd's main loop, every 10 ms instead of 100 ms (finer timing, same logic): READY at
  // Idle, then the gated ping. The loop's counter is sampled too, to prove the stall is real.
  h.ctl().start();
  bool ready = false;
  std::vector<std::pair<Clock::time_point, std::uint64_t>> counter;
  const auto t0 = Clock::now();
  while (!h.ctl().done() && Clock::now() - t0 < 60s) {
    h.drain();
    if (!ready) {
      for (const auto& e : h.events()) {
        if (e.type == daemon::Event::Type::state && e.state == daemon::Lifecycle::idle) {
          ASSERT_GT(notifier.ready(h.ctl().cycles()), 0);
          ready = true;
        }
      }
    }
    const auto now = Clock::now();
    const std::uint64_t cycles = h.ctl().cycles();
    counter.emplace_back(now, cycles);
    notifier.poll(cycles, now);
    std::this_thread::sleep_for(10ms);
  }
  notifier.stopping();
  const auto reports = h.wait(10.0);
  std::this_thread::sleep_for(100ms);  // the last datagrams reach the reader

  ASSERT_TRUE(ready) << "the controller never reached Idle";
  ASSERT_EQ(h.ctl().state(), daemon::Lifecycle::finished)
      << daemon::to_string(h.ctl().state()) << ": the stall must not fault the run";
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(trials));
  ASSERT_NE(g_stall_to.load(), 0) << "the stall hook never ran";
  const auto stall_from = at(g_stall_from);
  const auto stall_to = at(g_stall_to);
  ASSERT_GE(stall_to - stall_from, kStall);

  expect_the_loop_stood_still(counter, stall_from, stall_to);

  const auto [before, during, late_in_stall, after, first_after] =
      pings_around(sock.matching("WATCHDOG=1"), stall_from, stall_to);
  RecordProperty(
      "pings_before_during_after",
      std::to_string(before) + "/" + std::to_string(during) + "/" + std::to_string(after));
  EXPECT_GE(before, 1) << "no ping before the stall";
  EXPECT_LE(during, 1);
  EXPECT_EQ(late_in_stall, 0) << "pinged for a loop that has stood still";
  // Trials 2..6 after the stall: about 1 s at 1 kHz, so about ten pings; at least three.
  EXPECT_GE(after, 3) << "the pings did not resume after the stall";
  if (after > 0) {
    EXPECT_LT(first_after - stall_to, 500ms) << "the pings resumed late";
  }
  // And without the gate systemd would have been fooled: the main thread polled all along.
  EXPECT_GT(counter.size(), 100U);
}

// WatchdogGate on an injected clock: when WATCHDOG=1 is due, and above all when it is not (a
// loop whose cycle counter stands still must not be pinged for, or systemd never restarts it).
#include <chrono>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/service/notifier.hpp>

using akfilc::service::WatchdogGate;
using namespace std::chrono_literals;

namespace {

const WatchdogGate::Clock::time_point t0{std::chrono::seconds(1000)};

}  // namespace

TEST(WatchdogGate, OffWithoutAnInterval) {
  WatchdogGate g(0us);
  g.arm(0, t0);
  EXPECT_FALSE(g.armed());
  for (int k = 1; k < 100; ++k) EXPECT_FALSE(g.due(static_cast<std::uint64_t>(k), t0 + k * 1s));
}

TEST(WatchdogGate, NothingBeforeArm) {
  // Before READY systemd's watchdog does not run, and the bring-up is timed by TimeoutStartSec.
  WatchdogGate g(2s);
  EXPECT_FALSE(g.armed());
  EXPECT_FALSE(g.due(100, t0 + 10s));
}

TEST(WatchdogGate, AtMostEveryHalfIntervalAndOnlyWithProgress) {
  WatchdogGate g(2s);
  EXPECT_EQ(g.spacing(), 1s);
  g.arm(10, t0);
  EXPECT_FALSE(g.due(50, t0 + 999ms)) << "earlier than half the interval";
  EXPECT_TRUE(g.due(100, t0 + 1s));
  EXPECT_FALSE(g.due(200, t0 + 1500ms)) << "half an interval since the last ping has not passed";
  EXPECT_FALSE(g.due(100, t0 + 2500ms)) << "the counter has not moved since the last ping";
  EXPECT_TRUE(g.due(101, t0 + 2600ms)) << "one cycle of progress is progress";
}

TEST(WatchdogGate, ProgressCountsAgainstTheLastPingNotTheLastCall) {
  // The counter moved once, right after a ping, then the main thread asked many times: by the
  // next half interval the loop has shown it was alive since the last ping.
  WatchdogGate g(1s);
  g.arm(0, t0);
  ASSERT_TRUE(g.due(1, t0 + 500ms));
  int pings = 0;
  for (int ms = 510; ms <= 1200; ms += 10) pings += g.due(2, t0 + ms * 1ms) ? 1 : 0;
  EXPECT_EQ(pings, 1);
}

TEST(WatchdogGate, AStalledCounterStopsThePingsAndProgressResumesThem) {
  // 100 Hz loop, main thread polling every 100 ms, WatchdogSec 2 s. The loop stalls from 5.05 s
  // to 12.05 s: one more ping after 5.05 s (at 6 s, for the cycles of 5.0-5.05 s), none later in
  // the stall, and the first poll after it pings at once.
  WatchdogGate g(2s);
  g.arm(0, t0);
  const auto stall_from = t0 + 5050ms;
  const auto stall_to = t0 + 12050ms;
  std::vector<WatchdogGate::Clock::time_point> pings;
  for (int ms = 0; ms <= 20000; ms += 100) {
    const auto now = t0 + ms * 1ms;
    const auto loop_time = now < stall_from ? now : now < stall_to ? stall_from : now - 7s;
    const auto cycles = static_cast<std::uint64_t>((loop_time - t0) / 10ms);
    if (g.due(cycles, now)) pings.push_back(now);
  }
  int before = 0, during = 0, late_in_stall = 0, after = 0;
  for (const auto p : pings) {
    if (p <= stall_from) {
      ++before;
    } else if (p < stall_to) {
      ++during;
      if (p > stall_from + g.spacing()) ++late_in_stall;
    } else {
      ++after;
    }
  }
  EXPECT_EQ(before, 5);  // 1, 2, 3, 4, 5 s
  EXPECT_EQ(during, 1);  // 6 s
  EXPECT_EQ(late_in_stall, 0) << "pinged for a loop that has not moved for over half an interval";
  ASSERT_GE(after, 1);
  EXPECT_EQ(pings[static_cast<std::size_t>(before + during)], stall_to + 50ms)
      << "the first poll with progress after the stall pings at once";
  EXPECT_EQ(after, 8);  // 12.1, 13.1, ..., 19.1 s
  // From the last cycle before the stall to the last ping for it: under half an interval, so
  // systemd (no ping for 2 s) fires 2 to 3 s after the loop stopped.
  EXPECT_LE(pings[static_cast<std::size_t>(before + during - 1)] - stall_from, g.spacing());
}

TEST(WatchdogGate, DisarmStopsThePings) {
  WatchdogGate g(200ms);
  g.arm(0, t0);
  ASSERT_TRUE(g.due(10, t0 + 100ms));
  g.disarm();
  EXPECT_FALSE(g.armed());
  EXPECT_FALSE(g.due(20, t0 + 300ms));
}

TEST(WatchdogGate, SteadyPollingGivesOnePingPerHalfInterval) {
  // A 1 kHz counter polled every 10 ms for 10 s, WatchdogSec 200 ms: a ping every 100 ms.
  WatchdogGate g(200ms);
  g.arm(0, t0);
  std::vector<WatchdogGate::Clock::time_point> pings;
  for (int ms = 0; ms <= 10000; ms += 10) {
    if (g.due(static_cast<std::uint64_t>(ms), t0 + ms * 1ms)) pings.push_back(t0 + ms * 1ms);
  }
  ASSERT_EQ(pings.size(), 100U);
  for (std::size_t i = 1; i < pings.size(); ++i) EXPECT_EQ(pings[i] - pings[i - 1], 100ms);
}

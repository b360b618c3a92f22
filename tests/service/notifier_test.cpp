// ServiceNotifier against a test-bound NOTIFY_SOCKET: what systemd would receive, in which order,
// and nothing at all without NOTIFY_SOCKET or with a watchdog meant for another process.
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "notify_socket.hpp"
#include <akfilc/service/notifier.hpp>

using akfilc::service::ServiceNotifier;
using akfilc::test::NotifyEnvironment;
using akfilc::test::NotifySocket;
using namespace std::chrono_literals;

namespace {

std::vector<std::string> texts(const NotifySocket& s) {
  std::vector<std::string> out;
  for (const auto& m : s.messages()) out.push_back(m.text);
  return out;
}

/// Waits until `n` messages arrived (the reader thread polls every 20 ms), at most 2 s.
void wait_for(const NotifySocket& s, std::size_t n) {
  for (int i = 0; i < 200 && s.messages().size() < n; ++i) std::this_thread::sleep_for(10ms);
}

}  // namespace

TEST(ServiceNotifier, SendsReadyStatusGatedWatchdogAndStoppingInOrder) {
  NotifySocket sock;
  NotifyEnvironment env(sock.path(), 200000);
  ServiceNotifier n;
  ASSERT_TRUE(n.enabled());
  ASSERT_EQ(n.watchdog_interval(), 200ms);

  const auto t0 = ServiceNotifier::Clock::now();
  EXPECT_EQ(n.poll(5, t0), 0) << "a ping before READY";
  EXPECT_GT(n.ready(5, t0), 0);
  EXPECT_EQ(n.ready(6, t0), 0) << "READY is sent once";
  EXPECT_GT(n.status("trial 1: MAE X 1.0e-04\nY 2.0e-05"), 0);
  EXPECT_EQ(n.poll(50, t0 + 50ms), 0) << "before half the interval";
  EXPECT_GT(n.poll(50, t0 + 100ms), 0);
  EXPECT_EQ(n.poll(50, t0 + 300ms), 0) << "the counter has not moved";
  EXPECT_GT(n.poll(51, t0 + 400ms), 0);
  EXPECT_EQ(n.pings(), 2U);
  EXPECT_GT(n.stopping(), 0);
  EXPECT_EQ(n.stopping(), 0) << "STOPPING is sent once";
  EXPECT_EQ(n.poll(100, t0 + 1s), 0) << "a ping after STOPPING";
  EXPECT_EQ(n.ready(100, t0 + 1s), 0) << "READY after STOPPING";

  wait_for(sock, 5);
  std::this_thread::sleep_for(50ms);  // anything sent by mistake arrives too
  const std::vector<std::string> expected{"READY=1", "STATUS=trial 1: MAE X 1.0e-04 Y 2.0e-05",
                                          "WATCHDOG=1", "WATCHDOG=1", "STOPPING=1"};
  EXPECT_EQ(texts(sock), expected);
  for (const auto& m : sock.messages()) EXPECT_EQ(m.pid, getpid()) << m.text;
}

TEST(ServiceNotifier, NoOpWithoutNotifySocket) {
  NotifySocket sock;  // bound, but nobody is told where
  ::unsetenv("NOTIFY_SOCKET");
  ::setenv("WATCHDOG_USEC", "200000", 1);
  ServiceNotifier n;
  ::unsetenv("WATCHDOG_USEC");
  EXPECT_FALSE(n.enabled());
  EXPECT_EQ(n.watchdog_interval(), 0us) << "a watchdog without a socket to ping";
  const auto t0 = ServiceNotifier::Clock::now();
  EXPECT_EQ(n.ready(0, t0), 0);
  EXPECT_EQ(n.status("x"), 0);
  EXPECT_EQ(n.poll(100, t0 + 1s), 0);
  EXPECT_EQ(n.stopping(), 0);
  std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(sock.messages().empty());
}

TEST(ServiceNotifier, NoPingsWithoutWatchdogUsec) {
  NotifySocket sock;
  NotifyEnvironment env(sock.path(), 0);
  ServiceNotifier n;
  EXPECT_TRUE(n.enabled());
  EXPECT_EQ(n.watchdog_interval(), 0us);
  const auto t0 = ServiceNotifier::Clock::now();
  EXPECT_GT(n.ready(0, t0), 0);
  for (int k = 1; k <= 20; ++k) EXPECT_EQ(n.poll(static_cast<std::uint64_t>(k), t0 + k * 1s), 0);
  wait_for(sock, 1);
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(texts(sock), std::vector<std::string>{"READY=1"});
}

TEST(ServiceNotifier, AWatchdogMeantForAnotherProcessIsNotOurs) {
  // WATCHDOG_PID names the process systemd watches; a child that inherited the variables must
  // not ping on its behalf (sd_watchdog_enabled checks it).
  NotifySocket sock;
  NotifyEnvironment env(sock.path(), 200000);
  ::setenv("WATCHDOG_PID", std::to_string(getpid() + 1).c_str(), 1);
  ServiceNotifier other;
  EXPECT_EQ(other.watchdog_interval(), 0us);
  ::setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  ServiceNotifier ours;
  EXPECT_EQ(ours.watchdog_interval(), 200ms);
}

TEST(ServiceNotifier, AnUnreachableSocketIsReportedNotHidden) {
  NotifyEnvironment env("/tmp/akfilc-no-such-dir/notify", 200000);
  ServiceNotifier n;
  ASSERT_TRUE(n.enabled());
  EXPECT_LT(n.ready(0), 0);
  EXPECT_LT(n.status("x"), 0);
  EXPECT_LT(n.stopping(), 0);
}

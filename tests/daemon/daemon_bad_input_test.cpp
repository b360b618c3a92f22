// Bad input from the bus (issue 6): malformed CAN frames arriving while the daemon runs its
// trials. Every one is rejected by the CANopen decoder and counted (LoopStats::rejected_frames,
// in akf-ilcd's summary), none of them is acted on (no fault, no sample taken from it), and the
// run is the run without them.
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "daemon_harness.hpp"

using namespace akfilc;
using daemon::Lifecycle;

namespace {

/// Malformed frames of every kind the decoder knows, aimed at the daemon's own COB-IDs where
/// that makes them most dangerous (a TPDO of node 1 that is too short, an EMCY of node 2 that is
/// cut off, a heartbeat with no NMT state), none of them a valid CANopen message.
std::vector<can::Frame> malformed_frames() {
  std::vector<can::Frame> v;
  v.push_back(can::Frame::standard(0x181, {1, 2, 3}));           // TPDO1 of X, truncated
  v.push_back(can::Frame::standard(0x182, {0x37, 0x12, 0xFF}));  // TPDO1 of Y, truncated
  v.push_back(can::Frame::standard(0x082, {0x10, 0x23}));        // EMCY of Y, 2 of 8 bytes
  v.push_back(can::Frame::standard(0x701, {0x42}));              // heartbeat, no such state
  v.push_back(can::Frame::standard(0x702, {}));                  // heartbeat, empty
  v.push_back(can::Frame::standard(0x000, {0x99, 0x00}));        // NMT, no such command
  v.push_back(can::Frame::standard(0x080, {0}));                 // SYNC with counter 0 (1..240)
  v.push_back(can::Frame::standard(0x080, {1, 2}));              // SYNC, wrong length
  v.push_back(can::Frame::standard(0x7E5, {0x4C, 0, 0, 0, 0, 0, 0, 0}));  // no such service
  v.push_back(can::Frame::extended_id(0x181, {1, 2, 3, 4, 5, 6, 7, 8}));  // extended format
  can::Frame rtr = can::Frame::standard(0x181);
  rtr.remote = true;
  rtr.dlc = 8;
  v.push_back(rtr);  // remote request for X's TPDO1
  return v;
}

}  // namespace

TEST(DaemonBadInput, MalformedFramesDuringTheRunAreRejectedCountedAndChangeNothing) {
  constexpr int kTrials = 4;
  auto cfg = test::fast_config(test::fresh_dir("bad_frames"), kTrials);
  cfg.trial.period = 0.005;
  test::Harness h(cfg, nullptr, {}, false);
  const auto garbage = malformed_frames();
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> injected{0};
  h.ctl().start();
  // One malformed frame every 2 ms (5 times the sample rate's share of the bus) for the run.
  std::thread injector([&] {
    std::size_t i = 0;
    while (!stop) {
      h.inject(garbage[i++ % garbage.size()]);
      injected.fetch_add(1);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const auto reports = h.wait(60.0);
  stop = true;
  injector.join();

  EXPECT_EQ(h.ctl().state(), Lifecycle::finished) << daemon::to_string(h.ctl().fault_reason());
  ASSERT_EQ(reports.size(), static_cast<std::size_t>(kTrials));
  const auto& st = h.ctl().stats();
  const std::uint64_t rejected = st.rejected_frames.load();
  std::printf(
      "%llu malformed frames injected, %llu rejected by the daemon's decoder; samples "
      "missing %llu, rejected %llu\n",
      static_cast<unsigned long long>(injected.load()), static_cast<unsigned long long>(rejected),
      static_cast<unsigned long long>(st.missing_feedback.load()),
      static_cast<unsigned long long>(st.rejected_samples.load()));
  // Counted: all of them, but those that came after the loop's last poll.
  EXPECT_LE(rejected, injected.load());
  EXPECT_GE(rejected, injected.load() * 9 / 10);
  EXPECT_EQ(st.rejected_samples.load(), 0U) << "no malformed frame was taken for a position";
  for (const auto& r : reports) EXPECT_TRUE(r.learned) << "trial " << r.trial;
  // The drives rejected them too (they share the bus) and ran every trial.
  h.kill_drives();  // (their counters are theirs while they run)
  EXPECT_GE(h.sim().stats().rejected, rejected / 2);
  EXPECT_EQ(h.sim().stats().homings, static_cast<std::uint64_t>(2 * kTrials)) << "per node";

  // The run is the run without them: the same learning, to the last trial's error.
  auto clean_cfg = test::fast_config(test::fresh_dir("bad_frames_clean"), kTrials);
  clean_cfg.trial.period = 0.005;
  test::Harness clean(clean_cfg, nullptr, {}, false);
  const auto clean_reports = clean.run(60.0);
  ASSERT_EQ(clean_reports.size(), static_cast<std::size_t>(kTrials));
  for (std::size_t j = 0; j < 2; ++j) {
    const double with = reports.back().mae[j];
    const double without = clean_reports.back().mae[j];
    std::printf("axis %zu: last-trial MAE with malformed frames %.4e, without %.4e\n", j, with,
                without);
    EXPECT_NEAR(with, without, 0.05 * without) << "axis " << j;
  }
}

// The lockstep drives of the in-process harness (tests/support/lockstep_drives.hpp): what the
// daemon tests' verdicts rest on. Every SYNC returns with the drives' replies already queued for
// the master, however late their thread runs; drives that die no longer hold a SYNC up.
#include <chrono>

#include <gtest/gtest.h>

#include "../support/lockstep_drives.hpp"
#include "daemon_harness.hpp"
#include <akfilc/drive/can_master.hpp>

using namespace akfilc;

namespace {

drive::MasterConfig master_config(const drive::DriveSimConfig& d) {
  drive::MasterConfig m;
  for (const auto& a : d.axes)
    m.axes.push_back({a.name, a.node, a.position_step, a.command_step, {}, {}});
  m.heartbeat_timeout = 1.0;
  return m;
}

}  // namespace

TEST(LockstepDrives, EverySyncReturnsWithItsRepliesQueuedAndDeadDrivesHoldNothingUp) {
  const auto cfg = test::fast_config(test::fresh_dir("lockstep"), 1);
  drive::DriveSimConfig sc = cfg.bus.simulation;
  sc.faults.drop_fraction = 0.0;
  can::InMemoryBus bus(1024);
  auto master_ep = bus.connect();
  auto drive_ep = bus.connect();
  drive::DriveSimulator sim(sc);
  test::DriveThread drives;
  test::LockstepBus lockstep(*master_ep, drives, std::chrono::seconds(2));
  drives.start(sim, *drive_ep, 0);  // an ordinary thread: it may run late, and must not matter
  drive::CanMaster master(lockstep, master_config(sc));
  ASSERT_TRUE(master.bring_up(0.01, 5.0)) << drive::to_string(master.fault().fault);

  master.home(drive::monotonic_seconds());
  double u[drive::kMaxAxes] = {};
  for (int k = 0; k <= 200; ++k) {
    if (k > 0) master.send_commands(u);
    master.send_sync();
    master.poll(drive::monotonic_seconds());  // no wait: the replies are there already
    ASSERT_TRUE(master.all_fresh()) << "sample " << k;
    master.take_feedback();
    u[0] = u[1] = 0.5 * k;
  }
  EXPECT_EQ(master.late_replies(), 0U);
  EXPECT_EQ(lockstep.timeouts(), 0U);
  EXPECT_EQ(drives.syncs_taken(), sim.stats().syncs);

  drives.stop();
  const auto t0 = std::chrono::steady_clock::now();
  master.send_sync();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(500))
      << "a SYNC waited for drives that are gone";
  EXPECT_EQ(lockstep.timeouts(), 0U);
}

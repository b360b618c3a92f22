// The drive protocol end to end in one process: the CANopen master and the simulated drives on
// the in-memory bus (the same code that runs over SocketCAN in the vcan tests).
#include <atomic>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <sys/wait.h>
#include <thread>

#include <gtest/gtest.h>

#include "drive_protocol_support.hpp"
#include "trial_harness.hpp"
#include <akfilc/can/in_memory_bus.hpp>
#include <akfilc/config/yaml_reader.hpp>

using namespace akfilc;
using namespace akfilc::drive;
using namespace akfilc::drive_protocol_test;

TEST(DriveProtocol, TrialsOverTheBusEqualTheOfflinePlantBitForBit) {
  const DriveSimFile file = default_file();
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 5.0)) << to_string(master.fault().fault);
  std::vector<test::TrialCounts> trials;
  ASSERT_TRUE(test::run_trials(master, 4, 200, 0.0005, 1.0, trials))
      << to_string(master.fault().fault);
  for (int i = 0; i < 4; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const auto offline =
          test::offline_trial(file.config.axes[j], file.config.seed, i, static_cast<int>(j), 200);
      EXPECT_EQ(trials[i][j], offline) << "trial " << i << " axis " << j;
    }
  }
  EXPECT_EQ(master.rejected_frames(), 0U);
  EXPECT_FALSE(master.faulted());
}

// In csp the command is the target position 0x607A, in the drive's position units.
TEST(DriveProtocol, CspTrialsMoveThePlantByTheTargetPositionBitForBit) {
  DriveSimFile file = default_file();
  // A drive-command scale 1000x the position unit: a command taken as 0x2000 would show at once.
  for (auto& a : file.config.axes) a.command_step = 1000 * a.position_step;
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  MasterConfig m = test::master_config(file.config, 0.5);
  for (auto& a : m.axes) {
    a.mode = can::canopen::kModeCsp;
    a.command_step = a.position_step;
  }
  CanMaster master(*ep, m);
  ASSERT_TRUE(master.bring_up(0.01, 5.0)) << to_string(master.fault().fault);
  std::vector<test::TrialCounts> trials;
  ASSERT_TRUE(test::run_trials(master, 2, 200, 0.0005, 1.0, trials))
      << to_string(master.fault().fault);
  for (int i = 0; i < 2; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const auto& a = file.config.axes[j];
      EXPECT_EQ(trials[i][j], test::offline_trial(a, file.config.seed, i, static_cast<int>(j), 200,
                                                  a.position_step))
          << "trial " << i << " axis " << j;
    }
  }
  EXPECT_FALSE(master.faulted());
}

// A drive without the sample SYNC counter 0x2001 (this project's own object) refuses it in the
// TPDO1 mapping: the master maps 6 bytes instead, and the trials run as before.
TEST(DriveProtocol, ADriveWithoutTheSampleCounterRunsOnSixByteTpdos) {
  DriveSimFile file = default_file();
  file.config.faults.sdo.push_back({DriveFaults::Sdo::Kind::abort, file.config.axes[0].node, 0x1A00,
                                    3, can::canopen::sdo_abort_code::kNotMappable});
  can::InMemoryBus bus(8192);  // the spy keeps every frame of both trials
  auto ep = bus.connect();
  auto spy = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 5.0)) << describe(master.fault().sdo);
  std::vector<test::TrialCounts> trials;
  ASSERT_TRUE(test::run_trials(master, 2, 200, 0.0005, 1.0, trials))
      << to_string(master.fault().fault);
  for (int i = 0; i < 2; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_EQ(trials[i][j], test::offline_trial(file.config.axes[j], file.config.seed, i,
                                                  static_cast<int>(j), 200))
          << "trial " << i << " axis " << j;
    }
  }
  std::size_t six = 0, seven = 0;
  can::Frame f;
  while (!spy->receive(f, std::chrono::nanoseconds(0))) {
    const can::canopen::DecodeResult r = can::canopen::decode(f);
    const auto* t = r.get<can::canopen::Tpdo1>();
    if (t == nullptr) continue;
    const bool first = t->node.value() == file.config.axes[0].node;
    ++(first ? six : seven);
    EXPECT_EQ(f.dlc, first ? 6U : 7U) << can::to_string(f);
  }
  EXPECT_GE(six, 402U) << "node 1 answered every SYNC, in 6 bytes";
  EXPECT_GE(seven, 402U);
}

TEST(DriveProtocol, BringUpReachesOperationEnabledAndQuickStopDisables) {
  const DriveSimFile file = default_file();
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 5.0));
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(can::cia402::state_from_statusword(master.feedback(j).statusword),
              can::cia402::State::operation_enabled);
  }
  master.quick_stop();
  master.send_sync();
  master.take_feedback();
  ASSERT_TRUE(test::wait_fresh(master, 1.0));
  for (std::size_t j = 0; j < 2; ++j) {
    const auto st = can::cia402::state_from_statusword(master.feedback(j).statusword);
    EXPECT_NE(st, can::cia402::State::operation_enabled);
  }
}

TEST(DriveProtocol, StoppedHeartbeatIsDetectedWithinThreePeriods) {
  DriveSimFile file = default_file();
  file.config.faults.heartbeat_stop_after = 2.0;  // after the bring-up, commissioning included
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  const double period = file.config.heartbeat_period;
  const double timeout = 2.5 * period;
  CanMaster master(*ep, test::master_config(file.config, timeout));
  ASSERT_TRUE(master.bring_up(0.01, 5.0));
  // This thread checks every 5 ms when it gets the CPU: a check can only find the loss at the
  // time it runs, so the bound is the timeout plus the gap since the check before, as measured.
  const double t0 = monotonic_seconds();
  double checked = t0, previous = t0;
  master.poll(checked);
  master.check_heartbeats(checked);
  while (!master.faulted() && checked - t0 < 3.0) {
    test::sleep_until(monotonic_seconds() + 0.005);
    previous = checked;
    checked = monotonic_seconds();
    master.poll(checked);
    master.check_heartbeats(checked);
  }
  ASSERT_EQ(master.fault().fault, MasterFault::heartbeat_lost);
  const double last = master.last_heartbeat(static_cast<std::size_t>(master.fault().axis));
  const double gap = checked - previous;
  std::printf("detected %.3f s after the last heartbeat (timeout %.3f s, check gap %.3f s)\n",
              checked - last, timeout, gap);
  EXPECT_GT(checked - last, timeout) << "faulted before the timeout";
  EXPECT_LE(checked - last, timeout + gap) << "not found at the first check after the timeout";
}

// heartbeat_stop {trial, sample}: the heartbeat stops at a point in the run, however long the
// master took to get there (a test of the reaction must not depend on how fast the machine is).
TEST(DriveProtocol, HeartbeatStopsAtATrialsSampleAndTheDrivesGoOnAnswering) {
  DriveSimFile file = default_file();
  file.config.faults.heartbeat_stop_trial = 1;
  file.config.faults.heartbeat_stop_sample = 5;
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 1e6));  // never faults here
  ASSERT_TRUE(master.bring_up(0.01, 5.0)) << to_string(master.fault().fault);
  std::vector<test::TrialCounts> trials;
  ASSERT_TRUE(test::run_trials(master, 1, 20, 0.001, 5.0, trials));
  // Trial 0 is over: the heartbeat goes on.
  const double after_trial0 = monotonic_seconds();
  const auto heartbeat_since = [&](double t) {
    return master.last_heartbeat(0) > t && master.last_heartbeat(1) > t;
  };
  for (double t0 = monotonic_seconds(); !heartbeat_since(after_trial0);) {
    ASSERT_LT(monotonic_seconds() - t0, 30.0) << "no heartbeat after trial 0";
    master.poll(monotonic_seconds());
    test::sleep_until(monotonic_seconds() + 0.005);
  }
  // Trial 1 up to sample 6: from sample 5 on, no heartbeat, while every SYNC is answered.
  master.home(monotonic_seconds());
  master.send_sync();
  for (int k = 0; k <= 6; ++k) {
    ASSERT_TRUE(test::wait_fresh(master, 5.0)) << "sample " << k;
    master.take_feedback();
    double u[kMaxAxes] = {};
    master.send_commands(u);
    master.send_sync();
  }
  ASSERT_TRUE(test::wait_fresh(master, 5.0));
  // One heartbeat may have been on its way: let it arrive, then none for five periods.
  const double period = file.config.heartbeat_period;
  const auto poll_for = [&](double seconds) {
    for (const double end = monotonic_seconds() + seconds; monotonic_seconds() < end;) {
      master.poll(monotonic_seconds());
      test::sleep_until(monotonic_seconds() + 0.005);
    }
  };
  poll_for(2 * period);
  const double last[2] = {master.last_heartbeat(0), master.last_heartbeat(1)};
  poll_for(5 * period);
  EXPECT_EQ(master.last_heartbeat(0), last[0]) << "a heartbeat after trial 1, sample 5";
  EXPECT_EQ(master.last_heartbeat(1), last[1]) << "a heartbeat after trial 1, sample 5";
}

// After a stall of the loop itself, what arrived meanwhile may not be delivered yet: a timeout
// found on the first tick after it is judged again one tick later, and a heartbeat delivered in
// between clears it. Never two graces in a row, and none on a tick that came on time.
TEST(DriveProtocol, AHeartbeatTimeoutFoundJustAfterAStallIsJudgedOneTickLater) {
  const DriveSimFile file = default_file();
  can::InMemoryBus bus(64);
  auto master_ep = bus.connect();
  auto drive_ep = bus.connect();
  CanMaster master(*master_ep, test::master_config(file.config, 0.25));
  namespace co = can::canopen;
  const auto heartbeat = [&](int axis) {
    const auto node =
        static_cast<std::uint8_t>(file.config.axes[static_cast<std::size_t>(axis)].node);
    ASSERT_FALSE(
        drive_ep->send(co::encode(co::Heartbeat{co::NodeId(node), co::NmtState::operational})));
  };

  master.begin_bring_up(10.0, 5.0);  // the consumer's clock starts: last heartbeat 10.0 s
  master.check_heartbeats(10.2);
  EXPECT_FALSE(master.faulted()) << "within the timeout";

  // The loop stalled 0.4 s; the drives' heartbeats arrive only after its first tick.
  master.poll(10.6);
  master.check_heartbeats(10.6, true);
  EXPECT_FALSE(master.faulted()) << "a timeout found just after a stall waits one tick";
  heartbeat(0);
  heartbeat(1);
  master.poll(10.605);
  master.check_heartbeats(10.605, false);
  EXPECT_FALSE(master.faulted()) << "the heartbeats delivered after the stall count";

  // Silent drives: late at two ticks in a row is judged at the second.
  master.check_heartbeats(10.9, true);
  EXPECT_FALSE(master.faulted());
  master.check_heartbeats(10.91, true);
  ASSERT_TRUE(master.faulted()) << "no two graces in a row";
  EXPECT_EQ(master.fault().fault, MasterFault::heartbeat_lost);
  EXPECT_EQ(master.fault().axis, 0);
  EXPECT_NEAR(master.fault().silence, 10.91 - 10.605, 1e-9);

  // On time: no grace at all.
  CanMaster on_time(*master_ep, test::master_config(file.config, 0.25));
  on_time.begin_bring_up(10.0, 5.0);
  on_time.check_heartbeats(10.26);
  ASSERT_TRUE(on_time.faulted());
  EXPECT_NEAR(on_time.fault().silence, 0.26, 1e-9);
}

TEST(DriveProtocol, EmcySurfacesAsAFaultWithItsErrorCode) {
  DriveSimFile file = default_file();
  file.config.faults.emcy_trial = 1;
  file.config.faults.emcy_sample = 40;
  file.config.faults.emcy_node = 2;
  file.config.faults.emcy_code = 0x2310;  // continuous over-current
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 5.0));
  std::vector<test::TrialCounts> trials;
  EXPECT_FALSE(test::run_trials(master, 3, 100, 0.0005, 1.0, trials));
  EXPECT_EQ(trials.size(), 1U) << "trial 0 completes, trial 1 faults";
  EXPECT_EQ(master.fault().fault, MasterFault::emcy);
  EXPECT_EQ(master.fault().axis, 1);
  EXPECT_EQ(master.fault().emcy_code, 0x2310);
}

TEST(DriveProtocol, GlitchedPositionArrivesAsSent) {
  // The drive reports INT32_MAX at trial 0, sample 50; rejecting it is the controller's job.
  DriveSimFile file = default_file();
  file.config.faults.glitch_trial = 0;
  file.config.faults.glitch_sample = 50;
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 5.0));
  std::vector<test::TrialCounts> trials;
  ASSERT_TRUE(test::run_trials(master, 1, 100, 0.0005, 1.0, trials));
  EXPECT_EQ(trials[0][0][50], 2147483647);
  EXPECT_NE(trials[0][0][49], 2147483647);
  EXPECT_NE(trials[0][1][50], 2147483647);
}

TEST(DriveProtocol, DelayedRepliesComeWholeSyncPeriodsLate) {
  DriveSimFile file = default_file();
  file.config.faults.delay_syncs = 2;
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 5.0));
  // With a 2-SYNC delay, SYNC #0 of a trial brings no reply within the wait.
  master.home(monotonic_seconds());
  master.send_sync();
  EXPECT_FALSE(test::wait_fresh(master, 0.2));
}

// Found by tests/fuzz (fuzz_canopen checks what the master sends): SYNC went out without the
// CiA 301 counter, so the drives echoed none and a late reply counted as the current sample.
TEST(DriveProtocol, SyncCarriesTheCounterAndOnlyItsEchoIsFresh) {
  namespace co = can::canopen;
  can::InMemoryBus bus;
  auto master_ep = bus.connect();
  auto wire = bus.connect();
  MasterConfig cfg;
  cfg.axes.emplace_back();  // X, node 1, the default scales
  CanMaster master(*master_ep, cfg);
  for (int k = 1; k <= 245; ++k) {  // 1..240, then round again
    master.send_sync();
    can::Frame f;
    ASSERT_FALSE(wire->receive(f, std::chrono::nanoseconds(0)));
    const co::DecodeResult r = co::decode(f);
    ASSERT_NE(r.get<co::Sync>(), nullptr) << can::to_string(f);
    EXPECT_EQ(r.get<co::Sync>()->counter, (k - 1) % 240 + 1) << "SYNC #" << k;
  }
  // The last SYNC carried 5: a reply echoing 4 is late (its statusword still tells the drive's
  // state), one echoing 5 is the sample.
  ASSERT_FALSE(wire->send(co::encode(co::Tpdo1{co::NodeId(1), 0x0233, 10, 4})));
  master.poll(monotonic_seconds());
  EXPECT_FALSE(master.feedback(0).fresh);
  EXPECT_EQ(master.late_replies(), 1U);
  EXPECT_EQ(master.feedback(0).statusword, 0x0233);
  EXPECT_EQ(master.feedback(0).received, 1U);
  ASSERT_FALSE(wire->send(co::encode(co::Tpdo1{co::NodeId(1), 0x0237, 11, 5})));
  master.poll(monotonic_seconds());
  EXPECT_TRUE(master.feedback(0).fresh);
  EXPECT_EQ(master.feedback(0).counts, 11);
  // A drive that maps no counter (6 bytes) is taken as it is.
  master.take_feedback();
  ASSERT_FALSE(wire->send(co::encode(co::Tpdo1{co::NodeId(1), 0x0237, 12})));
  master.poll(monotonic_seconds());
  EXPECT_TRUE(master.feedback(0).fresh);
  EXPECT_EQ(master.feedback(0).counts, 12);
  EXPECT_EQ(master.late_replies(), 1U);
}

// Found by tests/interop (python-canopen as the master): after a SYNC without a counter, from a
// SYNC producer other than akf-ilcd, TPDO1 went out with 6 bytes although 3 objects (7 bytes)
// were mapped, and python-canopen refused every one as shorter than its mapping.
TEST(DriveProtocol, Tpdo1IsAsLongAsItsMappingAlsoAfterASyncWithoutCounter) {
  namespace co = can::canopen;
  DriveSimulator sim(default_file().config);
  can::InMemoryBus bus;
  auto drives = bus.connect();
  auto wire = bus.connect();
  sim.boot(*drives, 0.0);
  sim.on_frame(co::encode(co::Nmt{co::NmtCommand::start, std::nullopt}), *drives, 0.0);
  for (std::uint8_t counter : {std::uint8_t{0}, std::uint8_t{9}}) {
    sim.on_frame(co::encode(co::Sync{counter}), *drives, 0.01);
    int tpdos = 0;
    for (can::Frame f; !wire->receive(f, std::chrono::nanoseconds(0));) {
      if ((f.id & ~0x7FU) != co::kTpdo1Base) continue;  // the boot-ups
      ++tpdos;
      EXPECT_EQ(f.dlc, 7) << can::to_string(f);
      EXPECT_EQ(f.data[6], counter) << can::to_string(f);
    }
    EXPECT_EQ(tpdos, 2) << "SYNC counter " << int(counter);
  }
}

// Homing before each trial by a CiA 402 method (homing mode 6): the master against the simulated
// drives on the bench's simulated time. The SDO mode switches, the start edge and the statusword
// are checked frame by frame; the trial after it is the offline plant's bit for bit; an error,
// a stall and a method the drive lacks are each a clear fault, with nothing moved after it.

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bench.hpp"

using namespace akfilc;
using namespace akfilc::drive;
namespace co = can::canopen;
using test::Bench;

namespace {

constexpr int kN = 100;

MasterConfig by_method(const DriveSimConfig& sim, std::int8_t method, double timeout = 30.0) {
  MasterConfig m = test::master_config(sim, 0.5);
  for (auto& a : m.axes) {
    a.mode = co::kModeCsp;
    a.command_step = a.position_step;
    a.homing.kind = HomingConfig::Kind::method;
    a.homing.method = method;
    a.homing.timeout = timeout;
  }
  return m;
}

// SYNC #0 and kN samples of test_input, as the loop runs them after the homing.
test::TrialCounts run_trial(Bench& b, int trial) {
  CanMaster& m = b.master();
  test::TrialCounts t(m.axes());
  double u[kMaxAxes] = {};
  for (int k = 0; k <= kN; ++k) {
    if (k > 0) {
      for (std::size_t j = 0; j < m.axes(); ++j)
        u[j] = test::test_input(trial, static_cast<int>(j), k - 1, kN);
      m.send_commands(u);
    }
    m.send_sync();
    b.deliver();
    m.poll(b.now());
    for (std::size_t j = 0; j < m.axes(); ++j) {
      EXPECT_TRUE(m.feedback(j).fresh) << "trial " << trial << " sample " << k;
      t[j].push_back(m.feedback(j).counts);
    }
    m.take_feedback();
  }
  return t;
}

struct Sdo {
  unsigned node;
  std::uint16_t index;
  std::uint32_t value;
};

// The SDO writes (downloads) of the log, in order.
std::vector<Sdo> sdo_writes(const std::vector<can::Frame>& frames) {
  std::vector<Sdo> out;
  for (const can::Frame& f : frames) {
    const co::DecodeResult r = co::decode(f);
    const auto* s = r.get<co::Sdo>();
    if (s == nullptr || !s->to_server || s->command != co::SdoCommand::download_request) continue;
    std::uint32_t v = 0;
    for (int k = s->length - 1; k >= 0; --k) v = (v << 8) | s->data[static_cast<std::size_t>(k)];
    out.push_back({s->node, s->index, v});
  }
  return out;
}

}  // namespace

TEST(Homing, ByMethodTheDriveHomesInModeSixAndTheTrialsAreTheOfflineOnes) {
  const DriveSimConfig sim = test::sim_config();
  Bench b(sim, by_method(sim, 37));
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done) << describe(b.master().fault().sdo);
  EXPECT_EQ(b.sim().dictionary(0).get(0x6098, 0), 37) << "the method, written at bring-up";
  for (int i = 0; i < 2; ++i) {
    const std::size_t before = b.frames().size();
    ASSERT_EQ(b.home(), CanMaster::Homing::done) << to_string(b.master().fault().fault);
    for (std::size_t j = 0; j < 2; ++j) {
      EXPECT_EQ(b.sim().trial(j), i) << "the homing started the plant's trial " << i;
      EXPECT_EQ(b.sim().dictionary(j).get(0x6061, 0), co::kModeCsp) << "back in csp";
    }
    // Per node: 0x6060 = 6, the start edge (controlword 0x1F) only after it, then 0x6060 = 8.
    const std::vector<can::Frame> all = b.frames();
    const std::vector<can::Frame> homing(all.begin() + static_cast<long>(before), all.end());
    const std::vector<Sdo> w = sdo_writes(homing);
    for (unsigned node : {1U, 2U}) {
      std::vector<std::uint32_t> modes;
      for (const Sdo& s : w) {
        if (s.node == node && s.index == 0x6060) modes.push_back(s.value & 0xFF);
      }
      EXPECT_EQ(modes, (std::vector<std::uint32_t>{6, 8})) << "node " << node;
    }
    std::size_t edges = 0;
    for (const can::Frame& f : homing) {
      const co::DecodeResult r = co::decode(f);
      const auto* p = r.get<co::Rpdo1>();
      if (p != nullptr && p->controlword == 0x1F) ++edges;
    }
    EXPECT_GE(edges, 2U) << "controlword bit 4 to both nodes";
    const test::TrialCounts t = run_trial(b, i);
    for (std::size_t j = 0; j < 2; ++j) {
      const auto& a = sim.axes[j];
      EXPECT_EQ(t[j], test::offline_trial(a, sim.seed, i, static_cast<int>(j), kN, a.position_step))
          << "trial " << i << " axis " << j;
    }
  }
  EXPECT_FALSE(b.master().faulted());
}

TEST(Homing, AMethodWithAMoveTakesItsTimeAtTheSpeedWritten) {
  const DriveSimConfig sim = test::sim_config();
  MasterConfig m = by_method(sim, 19);
  for (auto& a : m.axes) a.homing.speed = 20000;  // counts/s: 200 counts per 10 ms SYNC
  Bench b(sim, m);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done) << describe(b.master().fault().sdo);
  EXPECT_EQ(b.sim().dictionary(1).get(0x6099, 1), 20000);
  ASSERT_EQ(b.home(), CanMaster::Homing::done);
  (void)run_trial(b, 0);
  // Trial 0 ends away from x0: the next homing moves back at 200 counts a SYNC; the axis
  // farthest from home decides.
  double distance = 0.0;
  for (std::size_t j = 0; j < 2; ++j) {
    const double x0 = std::round(sim.axes[j].plant.x0 / sim.axes[j].position_step);
    distance = std::max(distance, std::abs(b.master().feedback(j).counts - x0));
  }
  const double start = b.now();
  ASSERT_EQ(b.home(), CanMaster::Homing::done) << to_string(b.master().fault().fault);
  const double took = b.now() - start;
  ASSERT_GT(distance, 2000.0) << "trial 0 should end centimetres from home";
  EXPECT_GE(took, 0.01 * (distance / 200.0 - 1.0)) << "faster than the homing speed";
  EXPECT_LE(took, 0.01 * (distance / 200.0 + 20.0)) << "the move, the switches, nothing else";
  EXPECT_EQ(b.sim().trial(0), 1);
}

TEST(Homing, AHomingErrorFaultsNamingTheAxisAndNothingMovesAfter) {
  DriveSimConfig sim = test::sim_config();
  sim.faults.homing = {DriveFaults::Homing::Kind::error, 2, 1};  // node 2, before trial 1
  Bench b(sim, by_method(sim, 37));
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done);
  ASSERT_EQ(b.home(), CanMaster::Homing::done);
  (void)run_trial(b, 0);
  ASSERT_EQ(b.home(), CanMaster::Homing::failed);
  const FaultReport& f = b.master().fault();
  EXPECT_EQ(f.fault, MasterFault::homing_error) << to_string(f.fault);
  EXPECT_EQ(f.axis, 1);
  EXPECT_NE(f.emcy_code & can::cia402::sw::kHomingError, 0) << "the statusword, bit 13";
  EXPECT_EQ(b.sim().trial(1), 0) << "node 2 did not start trial 1";
  const std::size_t sent = b.frames().size();
  EXPECT_EQ(b.master().homing_step(b.now()), CanMaster::Homing::failed);
  EXPECT_EQ(b.frames().size(), sent) << "a failed homing sends nothing more";
}

TEST(Homing, AHomingThatNeverAttainsTimesOut) {
  DriveSimConfig sim = test::sim_config();
  sim.faults.homing = {DriveFaults::Homing::Kind::stall, 0, -1};  // the first axis, always
  Bench b(sim, by_method(sim, 37, 1.5));
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done);
  const double start = b.now();
  ASSERT_EQ(b.home(), CanMaster::Homing::failed);
  const FaultReport& f = b.master().fault();
  EXPECT_EQ(f.fault, MasterFault::homing_timeout) << to_string(f.fault);
  EXPECT_EQ(f.axis, 0);
  EXPECT_EQ(f.sdo.kind, SdoFailure::Kind::none) << "no SDO transfer was in progress";
  EXPECT_GE(b.now() - start, 1.5);
  EXPECT_LE(b.now() - start, 1.6);
  EXPECT_EQ(b.sim().trial(0), -1) << "no trial began";
}

TEST(Homing, AMethodTheDriveLacksIsRefusedAtBringUpNamingTheAbort) {
  const DriveSimConfig sim = test::sim_config();
  Bench b(sim, by_method(sim, 1));  // index pulse, negative limit switch: not simulated
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::failed);
  const FaultReport& f = b.master().fault();
  EXPECT_EQ(f.fault, MasterFault::commissioning);
  EXPECT_EQ(f.sdo.index, 0x6098);
  EXPECT_EQ(f.sdo.kind, SdoFailure::Kind::aborted);
  EXPECT_EQ(f.sdo.abort_code, co::sdo_abort_code::kInvalidValue);
  EXPECT_NE(describe(f.sdo).find("homing method"), std::string::npos) << describe(f.sdo);
  EXPECT_EQ(b.motion_frames(), 0U);
}

TEST(Homing, TheEdgeStaysTheDefaultAndAMixedGantryHomesMethodAxesFirst) {
  const DriveSimConfig sim = test::sim_config();
  MasterConfig m = by_method(sim, 37);
  m.axes[1].homing = {};  // Y: the edge
  Bench b(sim, m);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done);
  ASSERT_EQ(b.home(), CanMaster::Homing::done);
  EXPECT_EQ(b.sim().trial(0), 0);
  EXPECT_EQ(b.sim().trial(1), 0);
  // Y's edge goes out after X is back in csp: the last SDO write precedes Y's controlword 0x1F.
  const std::vector<can::Frame> all = b.frames();
  long last_sdo = -1;
  long y_edge = -1;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const co::DecodeResult r = co::decode(all[i]);
    if (const auto* s = r.get<co::Sdo>(); s && s->to_server) last_sdo = static_cast<long>(i);
    if (const auto* p = r.get<co::Rpdo1>(); p && p->node.value() == 2 && p->controlword == 0x1F)
      y_edge = static_cast<long>(i);
  }
  EXPECT_GT(y_edge, last_sdo);
  const test::TrialCounts t = run_trial(b, 0);
  EXPECT_EQ(t[1], test::offline_trial(sim.axes[1], sim.seed, 0, 1, kN, sim.axes[1].position_step));
}

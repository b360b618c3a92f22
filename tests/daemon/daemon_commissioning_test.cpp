// The daemon's bring-up commissions the in-process drives by SDO: a wrong identity or a wrong
// value read back is a Fault `commissioning` naming node, object and values, before any SYNC.

#include <gtest/gtest.h>

#include "daemon_harness.hpp"

using namespace akfilc;
using daemon::FaultReason;
using daemon::Lifecycle;

namespace {

struct Outcome {
  Lifecycle state;
  std::optional<daemon::Event> fault;
  std::size_t syncs = 0, rpdos = 0;
  std::size_t reports = 0;
};

Outcome run(const std::string& name, const std::function<void(daemon::DaemonConfig&)>& change) {
  auto cfg = test::fast_config(test::fresh_dir(name), 2);
  change(cfg);
  test::Harness h(cfg, nullptr);
  Outcome out;
  out.reports = h.run(30.0).size();
  out.state = h.ctl().state();
  for (const auto& e : h.events()) {
    if (e.type == daemon::Event::Type::fault && !out.fault) out.fault = e;
  }
  for (const auto& f : h.frames()) {
    const auto r = can::canopen::decode(f);
    if (r.get<can::canopen::Sync>()) ++out.syncs;
    if (r.get<can::canopen::Rpdo1>()) ++out.rpdos;
  }
  return out;
}

TEST(DaemonCommissioning, TheShippedConfigurationIsCommissionedAndRuns) {
  const Outcome o = run("d_comm_ok", [](auto& c) {
    c.axes[1].identity.vendor_id = c.bus.simulation.identity.vendor_id;
    c.axes[0].sdo.push_back({0x6065, 0, 4, 2000, 0x0007});
  });
  EXPECT_EQ(o.reports, 2U);
  EXPECT_FALSE(o.fault.has_value()) << daemon::to_string(o.fault->reason);
}

TEST(DaemonCommissioning, AWrongIdentityFaultsBeforeAnythingMoves) {
  const Outcome o = run("d_comm_id", [](auto& c) { c.axes[1].identity.serial = 0x1234; });
  EXPECT_EQ(o.state, Lifecycle::fault);
  ASSERT_TRUE(o.fault.has_value());
  EXPECT_EQ(o.fault->reason, FaultReason::commissioning);
  EXPECT_EQ(o.fault->axis, 1);
  EXPECT_EQ(drive::describe(o.fault->sdo),
            "node 2: 0x1018:04 (identity: serial number) is 0x00001002, the configuration "
            "expects 0x00001234");
  EXPECT_EQ(o.syncs, 0U) << "the drives were synchronised before commissioning passed";
  EXPECT_EQ(o.reports, 0U);
}

TEST(DaemonCommissioning, AWrongMappingReadBackFaultsBeforeAnythingMoves) {
  const Outcome o = run("d_comm_map", [](auto& c) {
    c.bus.simulation.faults.sdo.push_back(
        {drive::DriveFaults::Sdo::Kind::wrong_value, 1, 0x1600, 2, 0x20000010});
  });
  ASSERT_TRUE(o.fault.has_value());
  EXPECT_EQ(o.fault->reason, FaultReason::commissioning);
  EXPECT_EQ(drive::describe(o.fault->sdo),
            "node 1: 0x1600:02 (RPDO1 mapping entry 2) read back 0x20000010, expected 0x20000020");
  EXPECT_EQ(o.syncs, 0U);
}

}  // namespace

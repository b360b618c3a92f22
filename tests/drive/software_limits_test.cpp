// The drive's software position limits 0x607D, read at bring-up: where the drive reports them,
// they must leave the trials' travel free, or the bring-up fails naming the limit and the
// positions before anything moves; a drive without the object, or with both limits 0, is fine.
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "bench.hpp"

using namespace akfilc;
using namespace akfilc::drive;
namespace co = can::canopen;

namespace {

// The bring-up on the bench: its result, the fault, and the frames that could move a drive (SYNC,
// RPDO1) sent before the end (an NMT start is allowed: commissioning was done).
CanMaster::BringUp bring_up(const DriveSimConfig& sim, const MasterConfig& m, FaultReport& fault,
                            std::size_t& motion) {
  test::Bench b(sim, m);
  const CanMaster::BringUp r = b.bring_up(10.0);
  fault = b.master().fault();
  motion = 0;
  for (const can::Frame& f : b.frames()) {
    const co::DecodeResult d = co::decode(f);
    if (d.get<co::Sync>() || d.get<co::Rpdo1>()) ++motion;
  }
  return r;
}

struct LimitsCase {
  DriveSimConfig sim =
      load_drive_sim_config(std::string(AKFILC_SOURCE_DIR) + "/config/drive-sim.yaml").config;
  MasterConfig master = test::master_config(sim, 0.5);
  LimitsCase() {
    for (auto& a : master.axes) a.travel = std::array<std::int32_t, 2>{-1000, 150000};
  }
};

}  // namespace

TEST(SoftwareLimits, LimitsAroundTheTravelAndNoLimitsBothPass) {
  LimitsCase s;
  s.sim.axes[0].software_limits = {-2000, 200000};  // X: set, and wide enough
  FaultReport f;
  std::size_t motion = 0;
  EXPECT_EQ(bring_up(s.sim, s.master, f, motion), CanMaster::BringUp::done)
      << describe(f.sdo);  // Y: both 0, no limits
}

TEST(SoftwareLimits, ALimitInsideTheTravelFailsNamingItBeforeAnythingMoves) {
  for (const bool max : {true, false}) {
    LimitsCase s;
    s.sim.axes[1].software_limits =
        max ? std::array<std::int32_t, 2>{-2000, 120000} : std::array<std::int32_t, 2>{0, 200000};
    FaultReport f;
    std::size_t motion = 0;
    ASSERT_EQ(bring_up(s.sim, s.master, f, motion), CanMaster::BringUp::failed);
    EXPECT_EQ(f.fault, MasterFault::commissioning);
    EXPECT_EQ(f.axis, 1);
    EXPECT_EQ(f.sdo.kind, SdoFailure::Kind::limit);
    EXPECT_EQ(describe(f.sdo),
              max ? "node 2: 0x607D:02 (software position limit max) is 120000 counts, below the "
                    "highest position the trials reach (150000 counts of 0x6064): the drive "
                    "would stop the axis mid-trial"
                  : "node 2: 0x607D:01 (software position limit min) is 0 counts, above the lowest "
                    "position the trials reach (-1000 counts of 0x6064): the drive would stop "
                    "the axis mid-trial");
    EXPECT_EQ(motion, 0U) << "a frame that could move a drive was sent";
  }
}

TEST(SoftwareLimits, ADriveWithoutTheObjectIsNotChecked) {
  LimitsCase s;
  for (std::uint8_t sub : {1, 2}) {
    s.sim.faults.sdo.push_back(
        {DriveFaults::Sdo::Kind::abort, 0, 0x607D, sub, co::sdo_abort_code::kNoObject});
  }
  FaultReport f;
  std::size_t motion = 0;
  EXPECT_EQ(bring_up(s.sim, s.master, f, motion), CanMaster::BringUp::done) << describe(f.sdo);
  // Another abort of the same object is a failure like any other.
  s.sim.faults.sdo = {{DriveFaults::Sdo::Kind::abort, 0, 0x607D, 2, co::sdo_abort_code::kReadOnly}};
  EXPECT_EQ(bring_up(s.sim, s.master, f, motion), CanMaster::BringUp::failed);
  EXPECT_EQ(f.sdo.kind, SdoFailure::Kind::aborted);
}

// Commissioning by SDO at bring-up: the master against the simulated drives' object dictionary,
// stepped in one thread on simulated time (no timing depends on the machine's load). What the
// master configured is read from the drives' dictionaries; every failure is a commissioning
// fault naming node, object and values, and nothing that moves a drive was sent before it.

#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bench.hpp"

using namespace akfilc;
using namespace akfilc::drive;
namespace co = can::canopen;

namespace {

using test::Bench;
using test::sim_config;

std::string why(CanMaster& m) {
  return std::string(to_string(m.fault().fault)) + ": " + describe(m.fault().sdo);
}

TEST(Commissioning, CspMapsTheTargetPositionAndRunsModeEight) {
  DriveSimConfig sim = sim_config();
  MasterConfig m = test::master_config(sim, 0.5);
  for (auto& a : m.axes) a.mode = co::kModeCsp;
  Bench b(sim, m);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done) << why(b.master());
  for (std::size_t j = 0; j < 2; ++j) {
    const ObjectDictionary& od = b.sim().dictionary(j);
    EXPECT_EQ(od.get(0x1600, 2), 0x607A0020) << "RPDO1: the target position, 32 bits";
    EXPECT_EQ(od.get(0x6060, 0), 8);
    EXPECT_EQ(od.get(0x6061, 0), 8) << "the drive runs cyclic synchronous position";
  }
}

TEST(Commissioning, ASampleCounterTheDriveCannotMapIsLeftOutOfTpdo1) {
  DriveSimConfig sim = sim_config();
  sim.faults.sdo.push_back({DriveFaults::Sdo::Kind::abort, sim.axes[1].node, 0x1A00, 3,
                            co::sdo_abort_code::kNotMappable});
  Bench b(sim);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done) << why(b.master());
  EXPECT_EQ(b.sim().dictionary(0).get(0x1A00, 0), 3) << "node 1 has the counter";
  EXPECT_EQ(b.sim().dictionary(1).get(0x1A00, 0), 2) << "node 2: 6 bytes, no counter";
  EXPECT_EQ(b.sim().dictionary(1).get(0x1600, 0), 2) << "RPDO1 untouched";
  // Refused otherwise (another abort), it is a failure like any other.
  sim.faults.sdo.back().value = co::sdo_abort_code::kReadOnly;
  Bench c(sim);
  EXPECT_EQ(c.bring_up(10.0), CanMaster::BringUp::failed);
}

TEST(Commissioning, ConfiguresEveryObjectBeforeAnythingMoves) {
  DriveSimConfig sim = sim_config();
  MasterConfig m = test::master_config(sim, 0.5);
  m.period = 0.0025;
  m.heartbeat_producer = 0.08;
  m.axes[1].sdo = {{0x6065, 0, 4, 4321, 0x0007}, {0x6072, 0, 2, 800, 0x0006}};
  m.axes[0].identity.vendor_id = sim.identity.vendor_id;
  m.axes[0].identity.serial = sim.identity.serial_base + sim.axes[0].node;
  Bench b(sim, m);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::done) << why(b.master());
  for (std::size_t j = 0; j < 2; ++j) {
    const ObjectDictionary& od = b.sim().dictionary(j);
    const unsigned node = sim.axes[j].node;
    EXPECT_EQ(od.get(0x1006, 0), 2500) << "communication cycle period, us";
    EXPECT_EQ(od.get(0x60C2, 1), 25);
    EXPECT_EQ(od.get(0x60C2, 2), -4);
    EXPECT_EQ(od.get(0x1017, 0), 80);
    EXPECT_EQ(od.get(0x1400, 1), 0x200 + node);
    EXPECT_EQ(od.get(0x1800, 1), 0x180 + node);
    EXPECT_EQ(od.get(0x1400, 2), 1);
    EXPECT_EQ(od.get(0x1800, 2), 1);
    EXPECT_EQ(od.get(0x1A00, 0), 3);
    EXPECT_EQ(od.get(0x1A00, 3), 0x20010008);
    EXPECT_EQ(od.get(0x6061, 0), -1);
    EXPECT_EQ(b.master().commissioning(j).identity()[0], sim.identity.vendor_id);
    EXPECT_EQ(b.master().commissioning(j).identity()[3], sim.identity.serial_base + node);
  }
  EXPECT_EQ(b.sim().dictionary(1).get(0x6065, 0), 4321);
  EXPECT_EQ(b.sim().dictionary(1).get(0x6072, 0), 800);
  // Every SDO frame came before the first frame that could move a drive.
  const auto frames = b.frames();
  std::size_t last_sdo = 0, first_motion = frames.size();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const co::DecodeResult r = co::decode(frames[i]);
    ASSERT_TRUE(r.ok()) << can::to_string(frames[i]) << ": " << to_string(r.reason());
    if (r.get<co::Sdo>()) last_sdo = i;
    if ((r.get<co::Sync>() || r.get<co::Rpdo1>() || r.get<co::Nmt>()) &&
        first_motion == frames.size())
      first_motion = i;
  }
  EXPECT_LT(last_sdo, first_motion);
  EXPECT_EQ(b.master().rejected_frames(), 0U);
}

struct FailureCase {
  const char* name;
  DriveFaults::Sdo fault;        // injected into the drives (kind, node, index, sub, value)
  std::vector<SdoWrite> writes;  // extra writes for axis X
  SdoFailure::Kind kind;
  std::uint16_t index;
  std::uint8_t subindex;
  std::uint32_t abort_code;
  const char* message;  // part of describe()
};

class CommissioningFails : public ::testing::TestWithParam<FailureCase> {};

TEST_P(CommissioningFails, WithAFaultNamingNodeObjectAndValues) {
  const FailureCase& c = GetParam();
  DriveSimConfig sim = sim_config();
  if (c.fault.index != 0) sim.faults.sdo.push_back(c.fault);
  MasterConfig m = test::master_config(sim, 0.5);
  m.axes[0].sdo = c.writes;
  Bench b(sim, m);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::failed);
  const FaultReport& f = b.master().fault();
  ASSERT_EQ(f.fault, MasterFault::commissioning) << to_string(f.fault);
  EXPECT_EQ(f.axis, 0);
  EXPECT_EQ(f.sdo.kind, c.kind);
  EXPECT_EQ(f.sdo.node, sim.axes[0].node);
  EXPECT_EQ(f.sdo.index, c.index);
  EXPECT_EQ(f.sdo.subindex, c.subindex);
  EXPECT_EQ(f.sdo.abort_code, c.abort_code);
  const std::string text = describe(f.sdo);
  EXPECT_NE(text.find("node 1: "), std::string::npos) << text;
  EXPECT_NE(text.find(c.message), std::string::npos) << text;
  EXPECT_EQ(b.motion_frames(), 0U) << "a frame that could move a drive was sent";
}

using K = DriveFaults::Sdo::Kind;
INSTANTIATE_TEST_SUITE_P(
    Sdo, CommissioningFails,
    ::testing::Values(
        FailureCase{"no_answer",
                    {K::no_answer, 1, 0x1017, 0, 0},
                    {},
                    SdoFailure::Kind::timeout,
                    0x1017,
                    0,
                    0x05040000,
                    "no SDO answer writing 0x1017:00 (heartbeat producer time) (3 tries)"},
        FailureCase{"abort",
                    {K::abort, 1, 0x60C2, 1, 0x06090030},
                    {},
                    SdoFailure::Kind::aborted,
                    0x60C2,
                    1,
                    0x06090030,
                    "SDO abort 0x06090030 (invalid value for parameter) writing 0x60C2:01"},
        FailureCase{"wrong_mapping_read_back",
                    {K::wrong_value, 1, 0x1A00, 2, 0x60630020},
                    {},
                    SdoFailure::Kind::mismatch,
                    0x1A00,
                    2,
                    0,
                    "0x1A00:02 (TPDO1 mapping entry 2) read back 0x60630020, expected 0x60640020"},
        FailureCase{"mode_not_taken",
                    {K::wrong_value, 1, 0x6061, 0, 0},
                    {},
                    SdoFailure::Kind::mismatch,
                    0x6061,
                    0,
                    0,
                    "0x6061:00 (modes of operation display) read back 0x00000000, expected "
                    "0x000000FF"},
        FailureCase{"unknown_object",
                    {},
                    {{0x2FFF, 0, 4, 1, 0x0007}},
                    SdoFailure::Kind::aborted,
                    0x2FFF,
                    0,
                    0x06020000,
                    "(object does not exist in the object dictionary) writing"},
        FailureCase{"no_subindex",
                    {},
                    {{0x6065, 3, 4, 1, 0x0007}},
                    SdoFailure::Kind::aborted,
                    0x6065,
                    3,
                    0x06090011,
                    "(sub-index does not exist)"},
        FailureCase{"read_only",
                    {},
                    {{0x6041, 0, 2, 1, 0x0006}},
                    SdoFailure::Kind::aborted,
                    0x6041,
                    0,
                    0x06010002,
                    "(attempt to write a read only object) writing 0x6041:00"},
        FailureCase{"wrong_length",
                    {},
                    {{0x6065, 0, 1, 5, 0x0005}},
                    SdoFailure::Kind::aborted,
                    0x6065,
                    0,
                    0x06070013,
                    "length of service parameter too low"},
        FailureCase{"out_of_range",
                    {},
                    {{0x6072, 0, 2, 5000, 0x0006}},
                    SdoFailure::Kind::aborted,
                    0x6072,
                    0,
                    0x06090031,
                    "(value of parameter written too high)"},
        FailureCase{"device_type",
                    {K::wrong_value, 1, 0x1000, 0, 0x00020191},
                    {},
                    SdoFailure::Kind::mismatch,
                    0x1000,
                    0,
                    0,
                    "0x1000:00 (device type) read back 0x00000191, expected 0x00000192"}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(Commissioning, WrongIdentityIsRefusedWithBothValues) {
  DriveSimConfig sim = sim_config();
  sim.identity.product_code = 0x0403;
  MasterConfig m = test::master_config(sim, 0.5);
  m.axes[1].identity.product_code = 0x0402;
  Bench b(sim, m);
  ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::failed);
  EXPECT_EQ(b.master().fault().axis, 1);
  EXPECT_EQ(describe(b.master().fault().sdo),
            "node 2: 0x1018:02 (identity: product code) is 0x00000403, the configuration "
            "expects 0x00000402");
  EXPECT_EQ(b.motion_frames(), 0U);
}

TEST(Commissioning, ADriveThatBootsLateIsStillCommissioned) {
  // The first request is repeated until the node answers (within the bring-up timeout), far
  // beyond the 3 tries of 50 ms a transfer gets once the node has answered.
  Bench b(sim_config(), {}, /*boot=*/false);
  ASSERT_EQ(b.bring_up(10.0, 100.0 + 1.5), CanMaster::BringUp::done) << why(b.master());
}

TEST(Commissioning, ADriveThatNeverAnswersFailsAtTheBringUpTimeoutNamingTheObject) {
  Bench b(sim_config(), {}, /*boot=*/false);
  ASSERT_EQ(b.bring_up(2.0, 1e9), CanMaster::BringUp::failed);
  EXPECT_EQ(b.master().fault().fault, MasterFault::commissioning);
  EXPECT_EQ(b.master().fault().sdo.kind, SdoFailure::Kind::timeout);
  EXPECT_NE(describe(b.master().fault().sdo).find("no SDO answer reading 0x1000:00 (device type)"),
            std::string::npos)
      << describe(b.master().fault().sdo);
}

}  // namespace

// 0x60A8 SI unit position, where the drive reports a length: the configured metres per count
// must be that unit, or nothing moves; a drive that counts in other units, or lacks the object,
// is not checked.
TEST(Commissioning, APositionStepThatIsNotTheDrivesLengthUnitIsRefusedNamingBoth) {
  const DriveSimConfig sim = sim_config();  // 1e-6 m a count: 0x60A8 = 0xFA010000
  for (const double step : {1.0e-5, 2.5e-6}) {
    MasterConfig m = test::master_config(sim, 0.5);
    m.axes[1].position_step = step;
    Bench b(sim, m);
    ASSERT_EQ(b.bring_up(10.0), CanMaster::BringUp::failed) << step;
    const FaultReport& f = b.master().fault();
    EXPECT_EQ(f.axis, 1);
    EXPECT_EQ(f.sdo.kind, SdoFailure::Kind::unit) << why(b.master());
    EXPECT_EQ(describe(f.sdo),
              std::string("node 2: 0x60A8:00 (SI unit position) is 0xFA010000: the drive counts "
                          "0x6064 in 1e-6 m, but axes[].position_step is ") +
                  (step == 1.0e-5 ? "1e-5 m" : "no power of ten of a metre"));
    EXPECT_EQ(b.motion_frames(), 0U);
  }
  // Revolutions (0x41 is no length), or no object at all: not the master's to judge.
  MasterConfig m = test::master_config(sim, 0.5);
  m.axes[0].position_step = 2.5e-6;
  DriveSimConfig revolutions = sim;
  revolutions.faults.sdo.push_back(
      {DriveFaults::Sdo::Kind::wrong_value, sim.axes[0].node, 0x60A8, 0, 0xFC410000});
  Bench r(revolutions, m);
  EXPECT_EQ(r.bring_up(10.0), CanMaster::BringUp::done) << why(r.master());
  DriveSimConfig none = sim;
  none.faults.sdo.push_back(
      {DriveFaults::Sdo::Kind::abort, 0, 0x60A8, 0, co::sdo_abort_code::kNoObject});
  Bench n(none, m);
  EXPECT_EQ(n.bring_up(10.0), CanMaster::BringUp::done) << why(n.master());
}

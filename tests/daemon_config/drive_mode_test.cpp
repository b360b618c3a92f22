// axes[].mode: what RPDO1's command is. csp (the target position of the drive's servo loop) by
// default on real drives, raw (the plant's input) on the in-process drives; velocity and torque
// set-points refused with the reason; the learning hash of a raw axis as before the key existed.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>

using namespace akfilc;
using namespace akfilc::daemon;
namespace fs = std::filesystem;

namespace {

DaemonConfig load(const std::string& yaml) {
  const fs::path dir =
      fs::path(::testing::TempDir()) /
      ("mode-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
       ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  const std::string path = (dir / "d.yaml").string();
  std::ofstream(path) << yaml;
  return load_daemon_config(path);
}

std::string axes(const std::string& backend, const std::string& extra) {
  return "bus: {backend: " + backend +
         "}\n"
         "axes:\n"
         "  - {name: X, node: 1, position_step: 1.0e-6, x0: 0.0" +
         extra +
         ",\n"
         "     model: {numerator: [0.2], denominator: [1, -0.8]}}\n"
         "  - {name: Y, node: 2, position_step: 1.0e-6, x0: 0.02" +
         extra +
         ",\n"
         "     model: {numerator: [0.25], denominator: [1, -0.75]}}\n";
}

std::string error_of(const std::string& yaml) {
  try {
    (void)load(yaml);
  } catch (const ConfigError& e) {
    return e.key() + ": " + e.what();
  }
  return "loaded";
}

}  // namespace

TEST(DriveModeConfig, CspOnRealDrivesRawOnTheSimulatedOnes) {
  const DaemonConfig real = load(axes("socketcan", ""));
  EXPECT_EQ(real.axes[0].mode, DriveMode::csp);
  EXPECT_EQ(real.axes[0].command_step, 1.0e-6) << "csp: the position unit";
  const DaemonConfig sim = load(axes("simulated", ""));
  EXPECT_EQ(sim.axes[1].mode, DriveMode::raw);
  EXPECT_EQ(sim.axes[1].command_step, 1.0e-5) << "raw: the drive command's own default";
  EXPECT_EQ(load(axes("socketcan", ", mode: raw")).axes[1].mode, DriveMode::raw);
  EXPECT_EQ(load(axes("simulated", ", mode: csp")).axes[0].mode, DriveMode::csp);
}

TEST(DriveModeConfig, VelocityTorqueAndUnknownModesAreRefusedNamingTheKey) {
  for (const char* m : {"csv", "cst"}) {
    const std::string e = error_of(axes("socketcan", std::string(", mode: ") + m));
    EXPECT_NE(e.find("axes[0].mode"), std::string::npos) << e;
    EXPECT_NE(e.find("is not offered"), std::string::npos) << e;
  }
  const std::string e = error_of(axes("socketcan", ", mode: position"));
  EXPECT_NE(e.find("axes[0].mode"), std::string::npos) << e;
  EXPECT_NE(e.find("csp"), std::string::npos) << e;
}

TEST(DriveModeConfig, CspTakesTheTargetPositionInThePositionUnits) {
  EXPECT_EQ(load(axes("socketcan", ", command_step: 1.0e-6")).axes[0].command_step, 1.0e-6);
  const std::string e = error_of(axes("socketcan", ", command_step: 1.0e-5"));
  EXPECT_NE(e.find("axes[0].command_step"), std::string::npos) << e;
  EXPECT_NE(e.find("must equal position_step"), std::string::npos) << e;
}

TEST(DriveModeConfig, TheModeIsPartOfTheLearningHashAndRawHashesAsBefore) {
  const std::uint64_t raw = learning_hash(load(axes("socketcan", ", mode: raw")));
  const std::uint64_t csp = learning_hash(load(axes("socketcan", ", mode: csp")));
  EXPECT_NE(raw, csp) << "state learned on a set-point is no plant input";
  // The key written out or not, raw hashes alike: state saved before it existed still loads.
  EXPECT_EQ(learning_hash(load(axes("simulated", ""))),
            learning_hash(load(axes("simulated", ", mode: raw"))));
}

TEST(DriveModeConfig, TheTravelCheckedAgainstSoftwareLimitsIsTheReferencesRangeInCounts) {
  const DaemonConfig c = load(axes("simulated", ""));
  const Eigen::MatrixXd& r = c.trial.reference.table();
  for (std::size_t j = 0; j < 2; ++j) {
    const auto col = r.col(static_cast<Eigen::Index>(j));
    const double lo = std::min(col.minCoeff(), c.axes[j].x0);
    const double hi = std::max(col.maxCoeff(), c.axes[j].x0);
    const auto t = axis_travel(c, j);
    EXPECT_EQ(t[0], static_cast<std::int32_t>(std::lround(lo / 1.0e-6))) << j;
    EXPECT_EQ(t[1], static_cast<std::int32_t>(std::lround(hi / 1.0e-6))) << j;
    EXPECT_LT(t[0], t[1]);
  }
}

// axes[].homing: the edge by default, or a CiA 402 method with its timeout and speed (m/s, in
// the drive's position units per second); what homes the axis is not part of what it learned.
TEST(HomingConfig, TheEdgeByDefaultOrAMethodWithTimeoutAndSpeed) {
  EXPECT_EQ(load(axes("socketcan", "")).axes[0].homing.kind, drive::HomingConfig::Kind::edge);
  EXPECT_EQ(load(axes("socketcan", ", homing: edge")).axes[0].homing.kind,
            drive::HomingConfig::Kind::edge);
  const DaemonConfig c =
      load(axes("socketcan", ", homing: {method: 19, timeout: 12, speed: 0.05}"));
  const drive::HomingConfig& h = c.axes[1].homing;
  EXPECT_EQ(h.kind, drive::HomingConfig::Kind::method);
  EXPECT_EQ(h.method, 19);
  EXPECT_EQ(h.timeout, 12.0);
  EXPECT_EQ(h.speed, 50000U) << "0.05 m/s at 1 um a count";
  EXPECT_EQ(load(axes("socketcan", ", homing: {method: -3}")).axes[0].homing.method, -3)
      << "a manufacturer's method";
  EXPECT_EQ(learning_hash(c), learning_hash(load(axes("socketcan", ""))));
}

TEST(HomingConfig, WhatIsNoMethodIsRefusedNamingTheKey) {
  const struct {
    const char* extra;
    const char* key;
    const char* says;
  } cases[] = {
      {", homing: home", "axes[0].homing", "edge"},
      {", homing: {timeout: 5}", "axes[0].homing.method", "missing"},
      {", homing: {method: 0}", "axes[0].homing.method", "not a homing method"},
      {", homing: {method: 36}", "axes[0].homing.method", "not a homing method"},
      {", homing: {method: 99}", "axes[0].homing.method", "not a homing method"},
      {", homing: {method: 19, timeout: 0}", "axes[0].homing.timeout", ""},
      {", homing: {method: 19, speed: 1.0e-9}", "axes[0].homing.speed", "0x6099:01"},
      {", homing: {method: 19, sped: 1}", "axes[0].homing.sped", ""},
      {", sdo: [{index: 0x6098, type: i8, value: 19}]", "axes[0].sdo[0].index",
       "configures this object itself"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(axes("socketcan", c.extra));
    EXPECT_NE(e.find(c.key), std::string::npos) << c.extra << " -> " << e;
    EXPECT_NE(e.find(c.says), std::string::npos) << c.extra << " -> " << e;
  }
}

// The shipped hardware example: refused until its site-specific values (MEASURE ...) are
// measured and written in, with every one listed; once filled in, it loads as a service's file.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>

using namespace akfilc;
using namespace akfilc::daemon;
namespace fs = std::filesystem;

namespace {

const std::string kExample = std::string(AKFILC_SOURCE_DIR) + "/config/hardware-example.yaml";

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

/// The example with every placeholder replaced by what a site measured (here the csp-servo
/// scenario's axes), key by key in file order: the first occurrence is X's, the second Y's.
std::string measured_copy(const std::string& dir) {
  const std::map<std::string, std::vector<std::string>> values{
      {"node", {"1", "2"}},
      {"position_step", {"1.0e-6", "1.0e-6"}},
      {"u_max", {"0.5", "0.5"}},
      {"following_error_max", {"0.005", "0.005"}},
      {"x0", {"0.0", "0.02"}},
      {"method", {"19", "19"}},
      {"numerator", {"[0.2]", "[0.25]"}},
      {"denominator", {"[1, -0.8]", "[1, -0.75]"}}};
  std::map<std::string, std::size_t> seen;
  std::ostringstream out;
  for (std::string l : lines_of(kExample)) {
    const auto at = l.find(": MEASURE");
    if (at != std::string::npos) {
      const auto key_start = l.find_first_not_of(" -");
      const std::string key = l.substr(key_start, at - key_start);
      l = l.substr(0, at) + ": " + values.at(key).at(seen[key]++);
    }
    // The copy lives elsewhere: its relative DDS file is the shipped one.
    if (const auto dds = l.find("config: dds/"); dds != std::string::npos)
      l = l.substr(0, dds) + "config: " + AKFILC_SOURCE_DIR + "/config/" + l.substr(dds + 8);
    out << l << "\n";
  }
  const std::string path = dir + "/akf-ilcd.yaml";
  std::ofstream(path) << out.str();
  return path;
}

std::string temp_dir() {
  std::string tmpl = ::testing::TempDir() + "akfilc-placeholders-XXXXXX";
  if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return tmpl;
}

}  // namespace

TEST(ShippedConfig, HardwareExampleIsRefusedListingEveryValueToMeasure) {
  std::vector<int> expected_lines;
  const auto lines = lines_of(kExample);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find(": MEASURE") != std::string::npos)
      expected_lines.push_back(static_cast<int>(i + 1));
  }
  ASSERT_EQ(expected_lines.size(), 16U) << "8 values per axis are the site's to measure";
  try {
    (void)load_daemon_config(kExample);
    FAIL() << "the unmeasured example loaded";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.line(), expected_lines[0]);
    EXPECT_EQ(e.key(), "axes[0].node");
    EXPECT_NE(what.find("16 values in all"), std::string::npos) << what;
    for (int line : expected_lines) {
      EXPECT_NE(what.find(kExample + ":" + std::to_string(line) + ": axes["), std::string::npos)
          << "line " << line << " not listed:\n"
          << what;
    }
    EXPECT_NE(what.find("axes[1].model.denominator: the identified denominator [1, -a]"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("axes[0].position_step: metres per count of 0x6064 and 0x607A"),
              std::string::npos)
        << what;
  }
}

TEST(ShippedConfig, HardwareExampleLoadsOnceMeasured) {
  const std::string dir = temp_dir();
  const DaemonConfig c = load_daemon_config(measured_copy(dir));
  fs::remove_all(dir);
  EXPECT_EQ(c.bus.backend, BusBackend::socketcan);
  EXPECT_EQ(c.bus.interface, "can0");
  EXPECT_EQ(c.trial.trials, 0);
  EXPECT_EQ(c.state_dir, "/var/lib/akf-ilc");
  EXPECT_TRUE(c.bus.simulation.axes.empty());
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_EQ(c.axes[1].node, 2U);
  EXPECT_EQ(c.axes[1].x0, 0.02);
  EXPECT_DOUBLE_EQ(c.axes[0].nominal.a[0], 0.8);
  for (const AxisConfig& a : c.axes) {
    EXPECT_EQ(a.mode, DriveMode::csp) << "real drives take the learned set-point in csp";
    EXPECT_EQ(a.command_step, a.position_step) << "0x607A is in the position units of 0x6064";
  }
  // A service waits in Fault for an operator's reset-fault rather than exiting.
  EXPECT_EQ(c.trial.on_fault, TrialConfig::OnFault::wait);
  EXPECT_TRUE(c.dds.enabled);
}

TEST(DaemonConfig, APlaceholderAnywhereIsRefusedWithItsKeyAndLine) {
  const std::string dir = temp_dir();
  const std::string path = dir + "/d.yaml";
  std::ofstream(path) << "machine_id: m\nbus:\n  interface: MEASURE which CAN interface\n";
  try {
    (void)load_daemon_config(path);
    FAIL() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ":3: bus.interface: not measured yet (MEASURE): which CAN interface");
  }
  fs::remove_all(dir);
}

// YAML anchors let a node contain itself (`axes: &a [*a]`): an endless nesting
// that the placeholder walk must refuse instead of recursing until the stack overflows.
TEST(DaemonConfig, ANodeThatContainsItselfIsRefusedNotACrash) {
  const std::string dir = temp_dir();
  const std::string path = dir + "/cycle.yaml";
  std::ofstream(path) << "machine_id: m\naxes: &a [*a]\n";
  try {
    (void)load_daemon_config(path);
    FAIL() << "loaded";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 2) << e.what();
    EXPECT_NE(std::string(e.what()).find("nested more than 64 levels deep"), std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

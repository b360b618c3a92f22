// EDS files of the axes (axes[].eds): the shipped one passes, a broken one names the file, the
// object and what is wrong.
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config_test_support.hpp"
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/simulation/drive_sim.hpp>
#include <akfilc/simulation/scenario.hpp>

using namespace akfilc::daemon::config_test;

// --- EDS files (axes[].eds) --------------------------------------------------------------------

namespace {

// config/vcan.yaml with its axes' EDS replaced by a copy of the shipped one with `from` -> `to`.
std::string vcan_with_eds(TempDir& dir, const std::string& from, const std::string& to) {
  std::ifstream in(std::string(AKFILC_SOURCE_DIR) + "/config/eds/akf-ilc-drive-sim.eds");
  std::stringstream eds;
  eds << in.rdbuf();
  std::string text = eds.str();
  if (!from.empty()) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  }
  const std::string eds_path = dir.write("drive.eds", text);
  std::ifstream vin(std::string(AKFILC_SOURCE_DIR) + "/config/vcan.yaml");
  std::stringstream v;
  v << vin.rdbuf();
  std::string yaml = v.str();
  for (std::size_t at; (at = yaml.find("eds/akf-ilc-drive-sim.eds")) != std::string::npos;)
    yaml.replace(at, std::string("eds/akf-ilc-drive-sim.eds").size(), eds_path);
  const std::string dds = "config: dds/loopback.xml";
  yaml.replace(yaml.find(dds), dds.size(),
               "config: " + std::string(AKFILC_SOURCE_DIR) + "/config/dds/loopback.xml");
  return dir.write("vcan.yaml", yaml);
}

}  // namespace

TEST(EdsConfig, TheShippedVcanConfigurationPassesItsEds) {
  const DaemonConfig c = load_daemon_config(std::string(AKFILC_SOURCE_DIR) + "/config/vcan.yaml");
  ASSERT_EQ(c.axes.size(), 2U);
  EXPECT_NE(c.axes[0].eds.find("config/eds/akf-ilc-drive-sim.eds"), std::string::npos);
  EXPECT_EQ(c.axes[1].identity.vendor_id, 0x00000A1FU) << "hex in YAML";
}

TEST(EdsConfig, ABrokenEdsFailsNamingTheFileTheObjectAndWhatIsWrong) {
  struct Case {
    std::string from, to, problem;
  };
  const std::vector<Case> cases = {
      {"[1017]\nParameterName=Producer heartbeat time", "[1019]\nParameterName=x",
       "0x1017:00 (heartbeat producer time): not in the EDS; akf-ilcd writes it"},
      {"ParameterName=Interpolation time index\nObjectType=0x7\nDataType=0x0002",
       "ParameterName=Interpolation time index\nObjectType=0x7\nDataType=0x0005",
       "0x60C2:02 (interpolation time index): DataType is UNSIGNED8 (0x0005), akf-ilcd writes "
       "INTEGER8 (0x0002)"},
      {"ParameterName=COB-ID used by TPDO\nObjectType=0x7\nDataType=0x0007\nAccessType=rw",
       "ParameterName=COB-ID used by TPDO\nObjectType=0x7\nDataType=0x0007\nAccessType=const",
       "0x1800:01 (TPDO1 COB-ID): AccessType is const; akf-ilcd writes it"},
      {"VendorNumber=0x00000A1F", "VendorNumber=0x00000B00",
       "[DeviceInfo] VendorNumber differs from identity.vendor_id"},
      {"[1017]", "[1017", "INI syntax error"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.problem);
    TempDir dir;
    const std::string path = vcan_with_eds(dir, c.from, c.to);
    try {
      (void)load_daemon_config(path);
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.key(), "axes[0].eds") << what;
      EXPECT_NE(what.find((dir.path() / "drive.eds").string()), std::string::npos) << what;
      EXPECT_NE(what.find(c.problem), std::string::npos) << what;
    }
  }
}

TEST(EdsConfig, SdoWritesAreCheckedAgainstTheTypeAndTheObjectsAkfIlcdOwns) {
  TempDir dir;
  const std::string base = vcan_with_eds(dir, "", "");
  std::ifstream in(base);
  std::stringstream s;
  s << in.rdbuf();
  const auto with = [&](const std::string& sdo) {
    std::string yaml = s.str();
    const std::string anchor = "    identity: {vendor_id: 0x00000A1F, product_code: 0x00000402}  #";
    yaml.replace(yaml.find(anchor), 0, "    sdo: " + sdo + "\n");
    return dir.write("sdo.yaml", yaml);
  };
  const DaemonConfig ok =
      load_daemon_config(with("[{index: 0x6065, type: u32, value: 2000}, {index: 0x6072, type: "
                              "UNSIGNED16, value: 900}]"));
  ASSERT_EQ(ok.axes[0].sdo.size(), 2U);
  EXPECT_EQ(ok.axes[0].sdo[1].size, 2);
  EXPECT_EQ(ok.axes[0].sdo[1].data_type, 0x0006);
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"[{index: 0x6072, type: u16, value: 70000}]", "axes[0].sdo[0].value"},
      {"[{index: 0x6072, type: u64, value: 1}]", "axes[0].sdo[0].type"},
      {"[{index: 0x1017, type: u16, value: 50}]", "axes[0].sdo[0].index"},
      {"[{index: 0x6072, value: 1}]", "axes[0].sdo[0].type"},
      // Within the type but beyond the EDS's HighLimit of 0x6072 (3000).
      {"[{index: 0x6072, type: u16, value: 4000}]", "axes[0].eds"},
      // The EDS says 0x6065 is UNSIGNED32.
      {"[{index: 0x6065, type: i16, value: 5}]", "axes[0].eds"},
  };
  for (const auto& [sdo, key] : bad) {
    SCOPED_TRACE(sdo);
    try {
      (void)load_daemon_config(with(sdo));
      ADD_FAILURE() << "loaded";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }
}

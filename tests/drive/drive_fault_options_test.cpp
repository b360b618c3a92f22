// The simulated drives fault options (glitches, jumps, lost bursts) and their command line and
// file, end to end on the in-memory bus.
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

// The fault options that the loss and glitch tests over vcan use (akf-ilc-drive-sim --glitch,
// --glitch-jump, --lose): several glitches in one run, an impossible jump from the true position
// (no encoder extreme), and a burst of SYNCs whose replies never leave the drives.
TEST(DriveProtocol, GlitchListJumpsAndLostBurstsArriveAsInjected) {
  DriveSimFile file = default_file();
  using G = DriveFaults::Glitch;
  file.config.faults.glitches.push_back(
      G{0, 20, 2, false, std::numeric_limits<std::int32_t>::min()});
  file.config.faults.glitches.push_back(G{0, 30, 0, true, 50000});  // node 0: the first axis
  file.config.faults.glitches.push_back(G{0, 40, 1, true, -70000});
  file.config.faults.losses.push_back({0, 10, 3});
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 1.0));
  ASSERT_TRUE(master.bring_up(0.01, 5.0)) << to_string(master.fault().fault);
  constexpr int kN = 60;
  // One trial by hand: a lost reply is a SYNC without fresh feedback within the wait.
  std::vector<std::vector<std::int32_t>> got(2);
  std::vector<bool> fresh;
  master.home(monotonic_seconds());
  master.send_sync();
  for (int k = 0; k <= kN; ++k) {
    const bool f = test::wait_fresh(master, k >= 10 && k < 13 ? 0.05 : 1.0);
    fresh.push_back(f);
    for (std::size_t j = 0; j < 2; ++j) got[j].push_back(f ? master.feedback(j).counts : 0);
    master.take_feedback();
    if (k == kN) break;
    double u[kMaxAxes] = {};
    for (std::size_t j = 0; j < 2; ++j) u[j] = test::test_input(0, static_cast<int>(j), k, kN);
    master.send_commands(u);
    master.send_sync();
  }
  ASSERT_FALSE(master.faulted()) << to_string(master.fault().fault);
  const auto x = test::offline_trial(file.config.axes[0], file.config.seed, 0, 0, kN);
  const auto y = test::offline_trial(file.config.axes[1], file.config.seed, 0, 1, kN);
  for (int k = 0; k <= kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (k >= 10 && k < 13) {
      EXPECT_FALSE(fresh[i]) << "sample " << k << " was to be lost";
      continue;
    }
    ASSERT_TRUE(fresh[i]) << "sample " << k;
    // The plant steps on every SYNC, lost reply or not: the samples after the burst are the
    // offline ones.
    EXPECT_EQ(got[0][i], k == 30 ? x[i] + 50000 : k == 40 ? x[i] - 70000 : x[i]) << "X " << k;
    EXPECT_EQ(got[1][i], k == 20 ? std::numeric_limits<std::int32_t>::min() : y[i]) << "Y " << k;
  }
  EXPECT_EQ(drives.sim().stats().frames_dropped, 6U) << "3 SYNCs x 2 nodes";
}

// A jump near the encoder's end saturates instead of wrapping round to the other end.
TEST(DriveProtocol, GlitchJumpSaturatesAtTheInt32Range) {
  DriveSimFile file = default_file();
  file.config.faults.glitches.push_back(
      DriveFaults::Glitch{0, 5, 0, true, std::numeric_limits<std::int32_t>::max()});
  can::InMemoryBus bus(1024);
  auto ep = bus.connect();
  SimThread drives(bus, file.config);
  CanMaster master(*ep, test::master_config(file.config, 1.0));
  ASSERT_TRUE(master.bring_up(0.01, 5.0));
  std::vector<test::TrialCounts> trials;
  ASSERT_TRUE(test::run_trials(master, 1, 10, 0.0005, 1.0, trials));
  const auto x = test::offline_trial(file.config.axes[0], file.config.seed, 0, 0, 10);
  EXPECT_EQ(trials[0][0][5], x[5] >= 0 ? std::numeric_limits<std::int32_t>::max()
                                       : x[5] + std::numeric_limits<std::int32_t>::max());
  EXPECT_EQ(trials[0][0][4], x[4]);
}

// akf-ilc-drive-sim's flags for them: well-formed lists pass --check-config, malformed ones are
// usage errors (exit 2) naming the flag.
TEST(DriveSimCommandLine, GlitchAndLossFlagsAreChecked) {
  const std::string sim = AKFILC_DRIVE_SIM_PATH;
  const std::string cfg = std::string(AKFILC_SOURCE_DIR) + "/config/drive-sim.yaml";
  const std::string out = ::testing::TempDir() + "drive_sim_cli.out";
  const auto run = [&](const std::string& flags) {
    const int st =
        std::system((sim + " " + cfg + " " + flags + " --check-config >" + out + " 2>&1").c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  };
  EXPECT_EQ(run("--glitch 1,50,2147483647 --glitch 2,50,-2147483648,2 --glitch-jump 3,50,40000 "
                "--lose 4,60,3"),
            0);
  for (const char* bad :
       {"--glitch 1,50", "--glitch 1,50,1,2,3", "--glitch 1,50,x", "--glitch 1,50,1,9",
        "--glitch-jump 1,-1,5", "--lose 1,2,0", "--lose 1,2,3,4", "--glitch 1,50,2147483648"}) {
    EXPECT_EQ(run(bad), 2) << bad;
    const std::string flag = std::string(bad).substr(0, std::string(bad).find(' '));
    std::ifstream in(out);
    std::stringstream text;
    text << in.rdbuf();
    EXPECT_NE(text.str().find(flag), std::string::npos) << bad << ": " << text.str();
  }
}

TEST(DriveSimConfigFile, BadFilesNameTheKey) {
  const std::string dir = ::testing::TempDir();
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir + name) << text;
    return dir + name;
  };
  const std::string base =
      "scenario: paper\naxes:\n  - {name: X, node: 1}\n  - {name: Y, node: 2}\n";
  EXPECT_NO_THROW(load_drive_sim_config(write("ok.yaml", base)));
  const auto limited = load_drive_sim_config(
      write("lim.yaml",
            "scenario: paper\naxes:\n  - {name: X, node: 1, software_limits: [-0.1, 0.5]}\n"));
  EXPECT_EQ(limited.config.axes[0].software_limits, (std::array<std::int32_t, 2>{-100000, 500000}));
  struct Case {
    std::string text, key;
  };
  for (const Case& c :
       {Case{"scenario: paper\naxes:\n  - {name: X, node: 1}\n  - {name: Y, node: 1}\n",
             "axes[1].node"},
        Case{"scenario: paper\naxes:\n  - {name: Z, node: 1}\n", "axes[0].name"},
        Case{"scenario: paper\naxes:\n  - {name: X, node: 200}\n", "axes[0].node"},
        Case{"scenario: paper\naxes:\n  - {name: X, node: 1, software_limits: [0.2, 0.1]}\n",
             "axes[0].software_limits"},
        Case{"scenario: paper\naxes:\n  - {name: X, node: 1, software_limits: [0.1]}\n",
             "axes[0].software_limits"},
        Case{base + "faults: {drop_fraction: 1.5}\n", "faults.drop_fraction"},
        Case{base + "heartbeat: 1\n", "heartbeat"}}) {
    try {
      load_drive_sim_config(write("bad.yaml", c.text));
      ADD_FAILURE() << "no error for " << c.key;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what();
      EXPECT_GT(e.line(), 0) << e.what();
    }
  }
}

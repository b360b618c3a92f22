// Over a real SocketCAN vcan0 (label hil; tools/test runs it inside tools/vcan-vm where the kernel
// has no CAN): akf-ilcd with config/vcan.yaml and akf-ilc-drive-sim with config/drive-sim.yaml
// as separate processes, candump recording the bus. 20 trials at 100 Hz converge like the offline
// run of the paper scenario. The VM stalls for tens of ms now and then: no timing is asserted.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <signal.h>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "process_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/frame.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using test::Process;

namespace {
const char* kInterface = "vcan0";
constexpr int kTrials = 20;
}  // namespace

TEST(DaemonOverVcan, TwentyTrialsAgainstTheDriveSimProcessConvergeLikeTheOfflineRun) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  const std::string dir = test::fresh_dir("hil");
  const std::string state = dir + "/state";
  const std::string cfg =
      test::derived_config(dir, "vcan.yaml", "config/vcan.yaml",
                           {{"state_dir: out/state-vcan", "state_dir: " + state},
                            {"trials: 50", "trials: " + std::to_string(kTrials)}});
  std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
  const std::string dump = std::string(AKFILC_ARTIFACT_DIR) + "/candump-daemon-hil.log";
  const std::string log_file = std::string(AKFILC_ARTIFACT_DIR) + "/akf-ilcd-hil.log";

  Process candump({"candump", "-L", kInterface}, dump, dir + "/candump.err");
  ASSERT_TRUE(candump.started());
  Process sim({AKFILC_DRIVE_SIM_PATH, test::source_path("config/drive-sim.yaml"), "--interface",
               kInterface},
              dir + "/drive-sim.out", "");
  ASSERT_TRUE(sim.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the drives are on the bus
  ASSERT_TRUE(sim.running()) << sim.out();

  Process d({AKFILC_DAEMON_PATH, cfg}, dir + "/akf-ilcd.out", log_file);
  const auto st = d.wait(180.0);  // 20 x 2 s of trials, homing and learning in between
  const std::string log = d.err();
  sim.signal(SIGTERM);
  const auto sim_st = sim.wait(10.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // candump writes the last frames
  candump.signal(SIGINT);
  candump.wait(10.0);
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  EXPECT_TRUE(sim_st.exited && sim_st.code == 0) << test::describe(sim_st) << "\n" << sim.out();
  EXPECT_NE(log.find("bus: SocketCAN vcan0"), std::string::npos) << log;

  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTrials)) << log;
  // The VM (TCG) stalls for tens of ms now and then: a trial that loses more than 5 % of its
  // samples is (rightly) not learned from. Allow two such trials in twenty.
  int not_learned = 0;
  for (int i = 0; i < kTrials; ++i) {
    EXPECT_EQ(lines[static_cast<std::size_t>(i)].trial, i);
    if (!lines[static_cast<std::size_t>(i)].learned) ++not_learned;
  }
  EXPECT_LE(not_learned, 2) << log;
  const auto& last = lines.back();
  ASSERT_EQ(last.trial, kTrials - 1);
  ASSERT_EQ(last.mae.size(), 2U) << log;

  // The offline run of the same plants, seed and learning settings (akf-ilc-sim's akf-auto).
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  // Converging like the offline run: the mean MAE of the last five trials (one trial alone
  // varies by +-50 % with the noise) within 2x of the offline run's, and far below trial 0's.
  for (std::size_t j = 0; j < 2; ++j) {
    double off = 0.0;
    double got = 0.0;
    int n = 0;
    for (int i = kTrials - 5; i < kTrials; ++i) {
      off += offline.trials[static_cast<std::size_t>(i)][j].mae;
      const double m = lines[static_cast<std::size_t>(i)].mae[j];
      if (std::isfinite(m)) {
        got += m;
        ++n;
      }
    }
    off /= 5.0;
    got /= std::max(n, 1);
    std::printf("axis %zu: mean MAE of trials %d-%d over vcan %.3e, offline %.3e (ratio %.2f)\n", j,
                kTrials - 5, kTrials - 1, got, off, got / off);
    RecordProperty("mae_ratio_axis" + std::to_string(j), std::to_string(got / off));
    EXPECT_LT(got, 2.0 * off) << "axis " << j;
    EXPECT_LT(got, 0.01 * lines.front().mae[j]) << "axis " << j;
  }
  const auto loaded =
      persistence::load_state(state, daemon::learning_hash(daemon::load_daemon_config(cfg)));
  ASSERT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
  EXPECT_EQ(loaded.state.next_trial, kTrials);

  // The candump log (kept as an artifact) decodes with the documented mapping.
  std::ifstream in(dump);
  can::canopen::Decoder decoder;
  std::size_t syncs = 0, tpdo = 0, rpdo = 0, heartbeats = 0, frames = 0;
  for (std::string line; std::getline(in, line);) {
    ++frames;
    const auto frame = can::parse_frame(line);
    ASSERT_TRUE(frame.has_value()) << "unparsable candump line: " << line;
    const auto r = decoder.decode(*frame);
    ASSERT_TRUE(r.ok()) << line << ": " << to_string(r.reason());
    if (r.get<can::canopen::Sync>()) ++syncs;
    if (r.get<can::canopen::Tpdo1>()) ++tpdo;
    if (r.get<can::canopen::Rpdo1>()) ++rpdo;
    if (r.get<can::canopen::Heartbeat>()) ++heartbeats;
  }
  constexpr std::size_t kSamples = kTrials * 201U;
  // candump's own socket may drop frames when the VM stalls: most of the run must be there.
  EXPECT_GE(syncs, 9 * kSamples / 10);
  EXPECT_GE(tpdo, 2 * 9 * kSamples / 10);
  EXPECT_GE(rpdo, 2 * 9 * kSamples / 10);
  EXPECT_GT(heartbeats, 20U);
  RecordProperty("candump_frames", std::to_string(frames));
}

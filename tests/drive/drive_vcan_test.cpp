// Over a real SocketCAN vcan0 (label vcan; tools/test runs these inside tools/vcan-vm where the
// kernel has no CAN): this test is the CANopen master; akf-ilc-drive-sim and candump run as
// separate processes.
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <signal.h>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <vector>

#include <gtest/gtest.h>

#include "../support/candump_log.hpp"
#include "trial_harness.hpp"
#include <akfilc/can/socketcan_bus.hpp>

extern char** environ;

using namespace akfilc;
using namespace akfilc::drive;

namespace {

const char* kInterface = "vcan0";

class Child {
 public:
  explicit Child(std::vector<std::string> args, const std::string& stdout_file = "") {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (!stdout_file.empty()) {
      posix_spawn_file_actions_addopen(&fa, 1, stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                       0644);
    }
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawnp(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() { stop(); }
  bool running() const { return pid_ > 0; }
  /// SIGTERM (or `sig`) and wait; returns the exit status, or -1.
  int stop(int sig = SIGTERM) {
    if (pid_ <= 0) return status_;
    kill(pid_, sig);
    int st = 0;
    waitpid(pid_, &st, 0);
    pid_ = -1;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return status_;
  }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

DriveSimFile default_file() {
  return load_drive_sim_config(std::string(AKFILC_SOURCE_DIR) + "/config/drive-sim.yaml");
}

std::unique_ptr<can::SocketCanBus> master_bus(const DriveSimConfig& cfg) {
  can::SocketCanOptions o;
  o.interface = kInterface;
  for (const auto& a : cfg.axes) {
    o.filters.push_back(can::Filter::exact(0x180 + a.node));
    o.filters.push_back(can::Filter::exact(0x700 + a.node));
    o.filters.push_back(can::Filter::exact(0x580 + a.node));  // SDO responses (commissioning)
    o.filters.push_back(can::Filter::exact(0x080 + a.node));
  }
  return std::make_unique<can::SocketCanBus>(o);
}

std::vector<std::string> drive_sim(std::vector<std::string> extra) {
  std::vector<std::string> a{AKFILC_DRIVE_SIM_PATH,
                             std::string(AKFILC_SOURCE_DIR) + "/config/drive-sim.yaml",
                             "--interface", kInterface};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

}  // namespace

TEST(DriveOverVcan, TenTrialsAt100HzEqualTheOfflinePlantBitForBit) {
  const DriveSimFile file = default_file();
  std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
  const std::string log = std::string(AKFILC_ARTIFACT_DIR) + "/candump-drive-trials.log";
  Child candump(test::candump_command(kInterface), log);
  ASSERT_TRUE(candump.running());
  auto bus = master_bus(file.config);
  Child sim(drive_sim({}));
  ASSERT_TRUE(sim.running());
  CanMaster master(*bus, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 10.0)) << to_string(master.fault().fault);
  std::vector<test::TrialCounts> trials;
  // 100 Hz SYNC; a reply may take a VM stall (tens of ms) but must never go missing.
  ASSERT_TRUE(test::run_trials(master, 10, 200, 0.01, 1.0, trials))
      << to_string(master.fault().fault);
  for (int i = 0; i < 10; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const auto offline =
          test::offline_trial(file.config.axes[j], file.config.seed, i, static_cast<int>(j), 200);
      EXPECT_EQ(trials[i][j], offline) << "trial " << i << " axis " << j;
    }
  }
  master.quick_stop();
  master.disable();
  EXPECT_EQ(sim.stop(), 0) << "the drive simulator exits 0 on SIGTERM";
  EXPECT_TRUE(test::candump_caught_up(log, kInterface)) << "candump never logged its sentinel";
  candump.stop(SIGINT);

  // The candump log is kept as an artifact; every frame in it decodes with the documented mapping.
  const test::CandumpLog dumped = test::read_candump(log);
  ASSERT_TRUE(dumped.unparsable.empty()) << "unparsable candump line: " << dumped.unparsable[0];
  can::canopen::Decoder decoder;
  std::size_t syncs = 0, tpdo_x = 0, tpdo_y = 0, rpdo = 0, heartbeats = 0;
  const std::size_t lines = dumped.frames.size();
  for (const can::Frame& f : dumped.frames) {
    const auto r = decoder.decode(f);
    ASSERT_TRUE(r.ok()) << can::to_string(f) << ": " << to_string(r.reason());
    if (r.get<can::canopen::Sync>()) ++syncs;
    if (const auto* t = r.get<can::canopen::Tpdo1>()) (t->node.value() == 1 ? tpdo_x : tpdo_y) += 1;
    if (r.get<can::canopen::Rpdo1>()) ++rpdo;
    if (r.get<can::canopen::Heartbeat>()) ++heartbeats;
  }
  // Every reply reached the master (the trials above are bit for bit); on the bus, every frame
  // candump saw or its own socket reported dropped (a reader like any other, which a stalled VM
  // can hold off).
  constexpr std::size_t kSyncs = 10U * 201U;
  const std::size_t lost = dumped.dropped;
  EXPECT_GE(syncs + lost, kSyncs);
  EXPECT_GE(tpdo_x + lost, kSyncs);
  EXPECT_GE(tpdo_y + lost, kSyncs);
  EXPECT_GE(rpdo + lost, 2U * kSyncs);
  EXPECT_GT(heartbeats + lost, 10U);
  std::printf("candump dropped %zu frames\n", lost);
  std::printf("candump: %zu SYNC, %zu + %zu TPDO1, %zu RPDO1 of %zu SYNC periods\n", syncs, tpdo_x,
              tpdo_y, rpdo, kSyncs);
  RecordProperty("candump_frames", std::to_string(lines));
}

TEST(DriveOverVcan, StoppedHeartbeatIsDetectedWithinThreePeriods) {
  const DriveSimFile file = default_file();
  auto bus = master_bus(file.config);
  Child sim(drive_sim({"--heartbeat-stop-after", "1.5"}));
  const double period = file.config.heartbeat_period;
  CanMaster master(*bus, test::master_config(file.config, 2.5 * period));
  ASSERT_TRUE(master.bring_up(0.01, 10.0));
  const double t0 = monotonic_seconds();
  while (!master.faulted() && monotonic_seconds() - t0 < 10.0) {
    master.poll(monotonic_seconds());
    master.check_heartbeats(monotonic_seconds());
    test::sleep_until(monotonic_seconds() + 0.01);
  }
  const double detected = monotonic_seconds();
  ASSERT_EQ(master.fault().fault, MasterFault::heartbeat_lost);
  const double last = master.last_heartbeat(static_cast<std::size_t>(master.fault().axis));
  EXPECT_LE(detected - last, 3 * period);
  RecordProperty("heartbeat_detection_s", std::to_string(detected - last));
}

TEST(DriveOverVcan, EmcySurfacesAsAFaultWithItsErrorCode) {
  const DriveSimFile file = default_file();
  auto bus = master_bus(file.config);
  Child sim(drive_sim({"--emcy-trial", "1", "--emcy-sample", "40", "--emcy-code", "0x2310"}));
  CanMaster master(*bus, test::master_config(file.config, 0.5));
  ASSERT_TRUE(master.bring_up(0.01, 10.0));
  std::vector<test::TrialCounts> trials;
  EXPECT_FALSE(test::run_trials(master, 3, 100, 0.01, 1.0, trials));
  EXPECT_EQ(master.fault().fault, MasterFault::emcy);
  EXPECT_EQ(master.fault().axis, 0);
  EXPECT_EQ(master.fault().emcy_code, 0x2310);
}

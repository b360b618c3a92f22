// Over a real SocketCAN vcan0 (label hil; tools/test runs it inside tools/vcan-vm where the kernel
// has no CAN): akf-ilcd with config/vcan.yaml and akf-ilc-drive-sim with config/drive-sim.yaml
// as separate processes, candump recording the bus, and the operators' tools over DDS on
// loopback: akf-ilc-monitor --json from the start and one started late, akf-ilc-ctl stop at the
// end. 20 trials at 100 Hz converge like the offline run of the paper scenario; the monitor sees
// every trial's status of both axes in order; a monitor started while the daemon is paused gets the
// current picture from the durable history;
// the stop command ends the daemon cleanly with the drives disabled on the bus. The VM stalls for
// tens of ms now and then, more on a loaded host: no timing is asserted, and learning is judged
// against the offline run at the same number of learned trials.
#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <signal.h>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "../support/sanitizer.hpp"
#include "hil_checks.hpp"
#include "process_harness.hpp"
#include <akfilc/can/canopen.hpp>
#include <akfilc/can/frame.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/persistence/state_file.hpp>
#include <akfilc/simulation/drive_sim.hpp>

using namespace akfilc;
using test::Process;

namespace {
const char* kInterface = "vcan0";
constexpr int kTrials = 20;
constexpr int kDomain = 150;  // this test's own DDS domain (loopback only)
const char* kMachine = "gantry-vcan";

std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    // A last line cut short by the end of the process is not a sample.
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_discarded()) out.push_back(std::move(j));
  }
  return out;
}

/// A count of the daemon's summary line ("... missing feedback 3, ..."); -1 if absent.
long summary_count(const std::string& log, const std::string& what) {
  const std::regex re("summary: loop .*" + what + " ([0-9]+)");
  std::smatch m;
  return std::regex_search(log, m, re) ? std::stol(m[1].str()) : -1;
}

// The candump log (kept as an artifact) decodes with the documented mapping: every SYNC,
// command and reply on the bus, SYNC #0 half a period after the home commands, and the stop's
// quick stop and disable to both drives.
void expect_the_candump_log_as_documented(const std::string& dump) {
  const test::CandumpLog dumped = test::read_candump(dump);
  ASSERT_TRUE(dumped.unparsable.empty()) << "unparsable candump line: " << dumped.unparsable[0];
  const auto seconds = [](can::FrameClock::time_point t) {
    return std::chrono::duration<double>(t.time_since_epoch()).count();
  };
  can::canopen::Decoder decoder;
  std::size_t syncs = 0, tpdo = 0, rpdo = 0, heartbeats = 0, frames = 0;
  bool quick_stopped[2] = {false, false};
  bool disabled[2] = {false, false};
  // Each trial's home command (controlword bit 4) and the SYNC after it, a period apart (the
  // loop sends SYNC #0 at the tick after homing): closest seen, and how many homes were seen.
  double home_at = -1.0;  // s; < 0: no home command since the last SYNC
  double closest_home_to_sync = 1e9;
  std::size_t homes = 0;
  for (const can::Frame& f : dumped.frames) {
    ++frames;
    const can::Frame* frame = &f;
    const auto r = decoder.decode(f);
    ASSERT_TRUE(r.ok()) << can::to_string(f) << ": " << to_string(r.reason());
    if (r.get<can::canopen::Sync>()) {
      ++syncs;
      quick_stopped[0] = quick_stopped[1] = disabled[0] = disabled[1] = false;
      if (home_at >= 0.0 && frame->timestamp)
        closest_home_to_sync = std::min(closest_home_to_sync, seconds(*frame->timestamp) - home_at);
      home_at = -1.0;
    }
    if (const auto* p = r.get<can::canopen::Rpdo1>();
        p != nullptr && p->node.value() >= 1 && p->node.value() <= 2) {
      const std::size_t n = p->node.value() - 1U;
      if ((p->controlword & drive::kControlwordHome) != 0) {
        ++homes;
        // the last axis's home command before the SYNC
        if (frame->timestamp) home_at = seconds(*frame->timestamp);
      }
      if (p->controlword == 0x0002) quick_stopped[n] = true;
      if (p->controlword == 0x0000 && quick_stopped[n]) disabled[n] = true;
    }
    if (r.get<can::canopen::Tpdo1>()) ++tpdo;
    if (r.get<can::canopen::Rpdo1>()) ++rpdo;
    if (r.get<can::canopen::Heartbeat>()) ++heartbeats;
  }
  constexpr std::size_t kSamples = kTrials * 201U;
  // Every SYNC, command and reply was on the bus: what candump saw, and what its own socket
  // reported dropped when the VM held it off.
  std::printf("candump: %zu frames, %zu dropped by its socket\n", frames, dumped.dropped);
  EXPECT_GE(syncs + dumped.dropped, kSamples);
  EXPECT_GE(tpdo + dumped.dropped, 2 * kSamples);
  EXPECT_GE(rpdo + dumped.dropped, 2 * kSamples);
  EXPECT_GT(heartbeats + dumped.dropped, 20U);
  // Homing: SYNC #0 never right behind the home commands, where a drive could take it first
  // and run the trial one sample behind: the loop sends it at the first tick at least half a
  // period after them.
  EXPECT_GE(homes, kTrials) << "the home commands of most trials, both axes";
  std::printf("home command to SYNC #0: at least %.2f ms (%zu home commands)\n",
              closest_home_to_sync * 1e3, homes);
  // The loop waits 5 ms; the kernel stamps of the two frames can shift by a stall of the VM, so
  // 2 ms here. Sent in the same tick they were microseconds apart, and 0.42 ms at the next tick.
  EXPECT_GE(closest_home_to_sync, 0.002) << "SYNC #0 must come half a period after homing";
  // The stop command: after the last SYNC, quick stop (0x0002) and disable voltage (0x0000) to
  // both drives.
  EXPECT_TRUE(quick_stopped[0] && quick_stopped[1] && disabled[0] && disabled[1])
      << "quick stop " << quick_stopped[0] << quick_stopped[1] << " disable " << disabled[0]
      << disabled[1];
  ::testing::Test::RecordProperty("candump_frames", std::to_string(frames));
}

// The monitor saw every trial's status of both axes, in order, with the daemon's MAE (its log
// prints three digits), and how long after the trial's end each arrived.
void expect_the_monitor_saw_every_status(const std::string& monitor_out,
                                         const std::vector<test::TrialLine>& lines) {
  std::map<std::string, std::vector<nlohmann::json>> by_axis;
  std::vector<double> latency_ms;
  for (const auto& j : json_lines(monitor_out)) {
    if (j.value("topic", "") != "akfilc/trial_status") continue;
    by_axis[j.value("axis", "")].push_back(j);
    latency_ms.push_back(
        static_cast<double>(j.value("received_ns", 0LL) - j.value("trial_end_ns", 0LL)) * 1e-6);
  }
  const char* axes[] = {"X", "Y"};
  for (std::size_t a = 0; a < 2; ++a) {
    const auto& v = by_axis[axes[a]];
    ASSERT_EQ(v.size(), static_cast<std::size_t>(kTrials)) << axes[a] << "\n" << monitor_out;
    for (int i = 0; i < kTrials; ++i) {
      const auto& j = v[static_cast<std::size_t>(i)];
      EXPECT_EQ(j.value("trial", -1), i) << axes[a];
      const double logged = lines[static_cast<std::size_t>(i)].mae[a];
      if (j["mae"].is_number() && std::isfinite(logged)) {
        EXPECT_NEAR(j["mae"].get<double>(), logged, 0.01 * logged) << axes[a] << " trial " << i;
      }
    }
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  if (!latency_ms.empty()) {
    const double p50 = latency_ms[latency_ms.size() / 2];
    std::printf("trial end -> monitor: p50 %.1f ms, max %.1f ms over %zu statuses\n", p50,
                latency_ms.back(), latency_ms.size());
    ::testing::Test::RecordProperty("status_latency_p50_ms", std::to_string(p50));
    ::testing::Test::RecordProperty("status_latency_max_ms", std::to_string(latency_ms.back()));
  }
}

// Converging like the offline run of the same plants, seed and learning settings (akf-ilc-sim's
// akf-auto): the mean MAE of the last five trials (one trial alone varies by +-50 % with the
// noise) within 2x of the offline run's after as many updates.
void expect_convergence_as_offline(const std::vector<test::TrialLine>& lines, int not_learned) {
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const auto c = test::compare_with_offline(lines, offline, j, 5);
    ASSERT_GT(c.trials, 0) << "axis " << j;
    std::printf("axis %zu: mean MAE of trials %d-%d over vcan %.3e, offline %.3e (ratio %.2f)\n", j,
                kTrials - 5, kTrials - 1, c.daemon, c.offline, c.daemon / c.offline);
    ::testing::Test::RecordProperty("mae_ratio_axis" + std::to_string(j),
                                    std::to_string(c.daemon / c.offline));
    EXPECT_LT(c.daemon, 2.0 * c.offline) << "axis " << j;
    if (not_learned == 0) {
      EXPECT_LT(c.daemon, 0.01 * lines.front().mae[j]) << "axis " << j;
    }
  }
}

// A monitor started late gets the state and every axis's last status at once (the daemon is
// paused at home, so that what it receives can only be the durable history).
void expect_a_late_monitor_gets_the_picture(const std::vector<std::string>& command,
                                            const std::string& dir, Process& d) {
  Process late(command, dir + "/late.json", dir + "/late.err");
  const auto late_st = late.wait(40.0);
  EXPECT_TRUE(late_st.exited && late_st.code == 0) << test::describe(late_st) << late.err();
  const std::string log = d.err();  // read now: the last trial's line follows its state
  // Still paused: the log has caught up with the last trial, and no other can have ended.
  const long last_trial = static_cast<long>(test::trial_lines(log).size()) - 1;
  bool paused = false, x = false, y = false;
  for (const auto& j : json_lines(late.out())) {
    const std::string topic = j.value("topic", "");
    if (topic == "akfilc/state" && j.value("state", "") == "Paused") paused = true;
    if (topic == "akfilc/trial_status" && j.value("trial", -1L) == last_trial)
      (j.value("axis", "") == "X" ? x : y) = true;
  }
  EXPECT_TRUE(paused && x && y) << "late monitor: state Paused " << paused << ", trial "
                                << last_trial << " X " << x << " Y " << y << "\n"
                                << late.out();
}

// The learned state on disk, at `next_trial`.
void expect_state_saved_at(const std::string& state, const std::string& cfg, long next_trial) {
  const auto loaded =
      persistence::load_state(state, daemon::learning_hash(daemon::load_daemon_config(cfg)));
  ASSERT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
  EXPECT_EQ(loaded.state.next_trial, next_trial);
}

// config/vcan.yaml with this test's state, trials, DDS domain and timing.
std::string hil_config(const std::string& dir, const std::string& state) {
  return test::derived_config(
      dir, "vcan.yaml", "config/vcan.yaml",
      {{"state_dir: out/state-vcan", "state_dir: " + state},
       {"trials: 50", "trials: " + std::to_string(kTrials)},
       // stay up after the trials: akf-ilc-ctl stop ends the run
       {"when_done: exit", "when_done: idle"},
       {"domain_id: 0", "domain_id: " + std::to_string(kDomain)},
       {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")},
       // The loop beside the drives on vCPU 0 (as daemon_loss_hil_test.cpp): a VM stall then
       // delays both instead of losing the drives' replies.
       {"cpu: -1 ", "cpu: 0 "},
       // Under a sanitizer in the VM the drive-sim's heartbeats come late when the host is busy
       // (0.37 s seen): what is judged here is the learning, not the heartbeat supervision.
       {"heartbeat_timeout: 0.25",
        "heartbeat_timeout: " + std::to_string(0.25 * test::kTimingScale)}});
}

// akf-ilc-monitor or akf-ilc-ctl on this test's domain, for its machine.
std::vector<std::string> tool(const char* path, const std::vector<std::string>& args) {
  std::vector<std::string> v{path, "--domain", std::to_string(kDomain)};
  for (const std::string& a :
       {std::string("--dds-config"), test::source_path("config/dds/loopback.xml"),
        std::string("--machine"), std::string(kMachine)})
    v.push_back(a);
  v.insert(v.end(), args.begin(), args.end());
  return v;
}

// Every trial in the log in order, and a trial not learned from only with cause. No loss
// injected: a sample is missing only when a VM stall kept its reply past its tick, and the daemon
// counted that reply late when it came (a late y(N) excepted, no SYNC following it). A trial is
// (rightly) not learned from only with more than 5 % of its samples bad (more than 10 of 201 on
// an axis): what the run measured, not a fixed number of trials, is the allowance. not_learned:
// the trials not learned from.
void expect_every_trial_and_its_counts(const std::vector<test::TrialLine>& lines,
                                       const std::string& log, int& not_learned) {
  not_learned = 0;
  for (int i = 0; i < kTrials; ++i) {
    EXPECT_EQ(lines[static_cast<std::size_t>(i)].trial, i);
    if (!lines[static_cast<std::size_t>(i)].learned) ++not_learned;
  }
  const long missing = summary_count(log, "missing feedback");
  const long rejected = summary_count(log, "rejected samples");
  const long late_replies = summary_count(log, "late replies");
  ASSERT_TRUE(missing >= 0 && rejected >= 0 && late_replies >= 0) << log;
  std::printf("%d trials not learned; missing %ld, rejected %ld, late replies %ld\n", not_learned,
              missing, rejected, late_replies);
  // (A late y(N) is not counted late, no SYNC following it: one per axis and trial more.)
  EXPECT_LE(missing, late_replies + 2L * kTrials) << "samples missing, not late: lost";
  EXPECT_GE(missing + rejected, 11L * not_learned) << "a trial not learned from without cause";
}

}  // namespace

TEST(DaemonOverVcan, TwentyTrialsAgainstTheDriveSimProcessConvergeLikeTheOfflineRun) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  const std::string dir = test::fresh_dir("hil");
  const std::string state = dir + "/state";
  const std::string cfg = hil_config(dir, state);
  std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
  const std::string dump = std::string(AKFILC_ARTIFACT_DIR) + "/candump-daemon-hil.log";
  const std::string log_file = std::string(AKFILC_ARTIFACT_DIR) + "/akf-ilcd-hil.log";

  Process candump(test::candump_command(kInterface), dump, dir + "/candump.err");
  ASSERT_TRUE(candump.started());
  Process sim({"chrt", "-f", "79", "taskset", "-c", "0", AKFILC_DRIVE_SIM_PATH,
               test::source_path("config/drive-sim.yaml"), "--interface", kInterface},
              dir + "/drive-sim.out", "");
  ASSERT_TRUE(sim.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the drives are on the bus
  ASSERT_TRUE(sim.running()) << sim.out();

  Process monitor(tool(AKFILC_MONITOR_PATH, {"--json"}), dir + "/monitor.json",
                  dir + "/monitor.err");
  ASSERT_TRUE(monitor.started());
  Process d({AKFILC_DAEMON_PATH, cfg}, dir + "/akf-ilcd.out", log_file);

  // Half way: a monitor started late gets the state and every axis's last status at once. Judged
  // with the daemon paused at home, so that nothing new is published while the monitor joins:
  // what it receives can only be the durable history, however long a stalled VM takes.
  ASSERT_TRUE(test::wait_until([&] { return test::trial_lines(d.err()).size() >= 10; }, 120.0))
      << d.err();
  const auto ctl_command = [&](const std::string& command) {
    Process c(tool(AKFILC_CTL_PATH, {"--timeout", "10", command}), dir + "/ctl-" + command + ".out",
              dir + "/ctl-" + command + ".err");
    const auto cs = c.wait(30.0);
    EXPECT_TRUE(cs.exited && cs.code == 0) << command << ": " << test::describe(cs) << c.err();
  };
  ctl_command("pause");
  ASSERT_TRUE(
      test::wait_until([&] { return d.err().find("state Paused") != std::string::npos; }, 60.0))
      << d.err();
  expect_a_late_monitor_gets_the_picture(tool(AKFILC_MONITOR_PATH, {"--json", "--duration", "5"}),
                                         dir, d);
  ctl_command("resume");

  // After the 20 trials the daemon waits at home (when_done: idle) until told to stop.
  ASSERT_TRUE(
      test::wait_until([&] { return d.err().find("state Finished") != std::string::npos; }, 120.0))
      << d.err();
  Process ctl(tool(AKFILC_CTL_PATH, {"--timeout", "10", "stop"}), dir + "/ctl.out",
              dir + "/ctl.err");
  const auto ctl_st = ctl.wait(30.0);
  EXPECT_TRUE(ctl_st.exited && ctl_st.code == 0)
      << test::describe(ctl_st) << ctl.out() << ctl.err();
  const auto st = d.wait(30.0);
  const std::string log = d.err();
  monitor.signal(SIGTERM);
  monitor.wait(10.0);
  sim.signal(SIGTERM);
  const auto sim_st = sim.wait(10.0);
  EXPECT_TRUE(test::candump_caught_up(dump, kInterface)) << "candump never logged its sentinel";
  candump.signal(SIGINT);
  candump.wait(10.0);
  ASSERT_TRUE(st.exited && st.code == 0) << test::describe(st) << "\n" << log;
  EXPECT_TRUE(sim_st.exited && sim_st.code == 0) << test::describe(sim_st) << "\n" << sim.out();
  EXPECT_NE(log.find("bus: SocketCAN vcan0"), std::string::npos) << log;
  EXPECT_NE(log.find("command stop"), std::string::npos) << log;

  const auto lines = test::trial_lines(log);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kTrials)) << log;
  int not_learned = 0;
  ASSERT_NO_FATAL_FAILURE(expect_every_trial_and_its_counts(lines, log, not_learned));
  ASSERT_EQ(lines.back().trial, kTrials - 1);
  ASSERT_EQ(lines.back().mae.size(), 2U) << log;
  expect_convergence_as_offline(lines, not_learned);
  expect_the_monitor_saw_every_status(monitor.out(), lines);

  expect_state_saved_at(state, cfg, kTrials);
  expect_the_candump_log_as_documented(dump);
}

namespace {

// What the bus shows around a heartbeat loss: the last heartbeat before the master's quick
// stop, the quick stop, and the targets and SYNCs after it.
struct AfterTheLoss {
  std::optional<can::FrameClock::time_point> last_heartbeat, quick_stop;
  std::size_t after_stop_targets = 0, after_stop_syncs = 0;
};

AfterTheLoss read_the_loss(const test::CandumpLog& dumped) {
  AfterTheLoss out;
  auto& [last_heartbeat, quick_stop, after_stop_targets, after_stop_syncs] = out;
  can::canopen::Decoder decoder;
  for (const can::Frame& f : dumped.frames) {
    const can::Frame* frame = &f;
    const auto r = decoder.decode(f);
    if (!r.ok()) continue;
    if (r.get<can::canopen::Heartbeat>() != nullptr && !quick_stop)
      last_heartbeat = frame->timestamp;
    if (const auto* p = r.get<can::canopen::Rpdo1>()) {
      if (!quick_stop && p->controlword == 0x0002) {
        quick_stop = frame->timestamp;
      } else if (quick_stop && (p->command != 0 || (p->controlword & 0x000F) == 0x000F)) {
        ++after_stop_targets;  // a target or "enable operation" after the quick stop
      }
    }
    if (quick_stop && r.get<can::canopen::Sync>() != nullptr) ++after_stop_syncs;
  }
  return out;
}

}  // namespace

// Issue 6, heartbeat loss over vcan: akf-ilc-drive-sim stops its heartbeats mid-run. The daemon
// quick-stops within three heartbeat periods of the last heartbeat, faults with the reason, keeps
// the learned state, and sends no further target to the drives (read off the candump log).
TEST(DaemonOverVcan, HeartbeatLossQuickStopsWithinThreePeriodsAndNothingMovesAfter) {
  ASSERT_TRUE(std::filesystem::exists(std::string("/sys/class/net/") + kInterface))
      << kInterface << " is missing: run this test through tools/vcan-vm";
  const std::string dir = test::fresh_dir("hil_heartbeat");
  const std::string state = dir + "/state";
  const std::string cfg = test::derived_config(
      dir, "vcan.yaml", "config/vcan.yaml",
      {{"state_dir: out/state-vcan", "state_dir: " + state},
       {"trials: 50", "trials: 10"},
       {"enabled: true", "enabled: false"},  // no DDS in this one
       {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")}});
  std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
  const std::string dump = std::string(AKFILC_ARTIFACT_DIR) + "/candump-heartbeat-loss.log";
  Process candump(test::candump_command(kInterface), dump, dir + "/candump.err");
  ASSERT_TRUE(candump.started());
  // Heartbeats every 0.1 s until sample 50 of trial 1: trial 0 is learned and persisted first,
  // however long a loaded machine took to get there.
  Process sim({AKFILC_DRIVE_SIM_PATH, test::source_path("config/drive-sim.yaml"), "--interface",
               kInterface, "--heartbeat-stop-at", "1,50"},
              dir + "/drive-sim.out", "");
  ASSERT_TRUE(sim.started());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Process d({AKFILC_DAEMON_PATH, cfg}, dir + "/akf-ilcd.out", dir + "/akf-ilcd.err");
  const auto st = d.wait(60.0);
  const std::string log = d.err();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // anything the daemon still sent
  sim.signal(SIGTERM);
  sim.wait(10.0);
  EXPECT_TRUE(test::candump_caught_up(dump, kInterface)) << "candump never logged its sentinel";
  candump.signal(SIGINT);
  candump.wait(10.0);
  ASSERT_TRUE(st.exited && st.code == 3)
      << "a faulted daemon exits 3: " << test::describe(st) << "\n"
      << log;
  EXPECT_NE(log.find("drive heartbeat lost"), std::string::npos) << log;

  // The bus: the last heartbeat of each drive, then the master's quick stop, then no target.
  const test::CandumpLog dumped = test::read_candump(dump);
  ASSERT_TRUE(dumped.unparsable.empty()) << dumped.unparsable[0];
  // A frame candump missed could be the last heartbeat or a target after the stop.
  EXPECT_EQ(dumped.dropped, 0U) << "candump's socket dropped frames: the log is incomplete";
  const auto [last_heartbeat, quick_stop, after_stop_targets, after_stop_syncs] =
      read_the_loss(dumped);
  ASSERT_TRUE(last_heartbeat.has_value() && quick_stop.has_value()) << dump;
  const double reaction_s = std::chrono::duration<double>(*quick_stop - *last_heartbeat).count();
  std::printf(
      "heartbeat loss: quick stop %.3f s after the last heartbeat (period 0.1 s, timeout "
      "0.25 s)\n",
      reaction_s);
  RecordProperty("heartbeat_reaction_s", std::to_string(reaction_s));
  // Within three heartbeat periods (+ one 10 ms tick), or, when the VM held the loop longer, the
  // 0.25 s timeout, the tick and its grace tick after a stall, and the loop's own worst wake-up
  // of this run: the daemon cannot react before it runs.
  static const std::regex wake_re(R"(wake-up latency p50 [0-9]+ us p99 [0-9]+ us max ([0-9]+) us)");
  std::smatch wake;
  ASSERT_TRUE(std::regex_search(log, wake, wake_re)) << log;
  const double wake_max_s = std::stod(wake[1].str()) * 1e-6;
  std::printf("loop wake-up latency max %.3f s\n", wake_max_s);
  EXPECT_LE(reaction_s, std::max(3 * 0.1 + 0.02, 0.25 + 2 * 0.01 + wake_max_s));
  EXPECT_EQ(after_stop_targets, 0U) << "targets sent after the quick stop";
  EXPECT_EQ(after_stop_syncs, 0U) << "SYNC (the drives step) after the quick stop";

  // The learned state is there, at the first trial not completed.
  const auto lines = test::trial_lines(log);
  const auto loaded =
      persistence::load_state(state, daemon::learning_hash(daemon::load_daemon_config(cfg)));
  ASSERT_EQ(loaded.status, persistence::LoadStatus::loaded) << loaded.message;
  EXPECT_EQ(loaded.state.next_trial, static_cast<std::int64_t>(lines.size())) << log;
  EXPECT_EQ(lines.size(), 1U) << "the loss falls in trial 1: trial 0 is done";
}

// Issue 6 over a real SocketCAN vcan0 (label hil; tools/test runs it inside tools/vcan-vm where the
// kernel has no CAN): frame loss and glitched positions injected by akf-ilc-drive-sim, a separate
// process, against akf-ilcd with config/vcan.yaml (100 Hz, N = 200), process against process. The
// in-process counterparts are in tests/daemon/daemon_test.cpp (DaemonSafety.*FrameLoss*,
// GlitchedPosition*).
//
// What each run is measured by: the daemon's log (trial lines, the summary's loop statistics:
// overruns, missing feedback, rejected samples), its trials.csv and traces.csv (--out), the state
// file it persisted, akf-ilc-monitor --json on DDS (per trial and axis: learned, MAE, saturations,
// bad samples; per trial: the loop window's missing and rejected samples), and akf-ilc-drive-sim's
// own count of the frames it dropped on purpose. The numbers are printed (and kept as test
// properties).
//
// The VM (TCG, two vCPUs that are threads of a shared host) stalls a vCPU for tens of ms now and
// then. With the loop on one vCPU and the drives on the other, every such stall of the drives'
// vCPU longer than a period loses samples of its own (up to 50 of 201 in a trial on a loaded host,
// which refuses the trial). So the loop thread (realtime.cpu: 0) and akf-ilc-drive-sim (taskset -c
// 0, SCHED_FIFO just below the loop, as the in-process drives run) share vCPU 0: a stall then
// delays both, the drives answer each SYNC as soon as the loop sleeps, and what is lost is what
// was injected. Bounds on counts still leave room for the VM and say so.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <signal.h>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "process_harness.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using test::Process;

namespace {

const char* kInterface = "vcan0";
const char* kMachine = "gantry-vcan";
constexpr int kSamples = 200;  // config/vcan.yaml's N: y(0..N) is 201 samples per axis

/// One row of trials.csv.
struct CsvRow {
  long trial = -1;
  std::string axis;
  double mae = 0.0;
  bool learned = false;
  long overruns = 0;
};

/// The daemon's summary line: the loop's statistics over the whole run.
struct Summary {
  bool found = false;
  long cycles = 0, p50_us = 0, p99_us = 0, max_us = 0, overruns = 0, missing = 0, rejected = 0,
       saturations = 0;
};

/// Per trial, from akf-ilc-monitor --json: the trial status of each axis and the loop window.
struct TrialView {
  std::map<std::string, nlohmann::json> axis;  // X, Y -> akfilc/trial_status
  nlohmann::json window;                       // akfilc/loop_stats last_trial (this trial)
  long bad(const std::string& a) const {
    const auto it = axis.find(a);
    return it == axis.end() ? -1 : it->second.value("rejected_samples", -1L);
  }
  long window_missing() const {
    return window.is_object() ? window.value("missing_feedback", -1L) : -1;
  }
  long window_rejected() const {
    return window.is_object() ? window.value("rejected_samples", -1L) : -1;
  }
};

struct DaemonRun {
  test::ExitStatus status;
  std::string log;      // the daemon's stderr (spdlog)
  std::string sim_out;  // akf-ilc-drive-sim's stderr
  std::vector<test::TrialLine> lines;
  std::vector<CsvRow> csv;
  Summary summary;
  std::map<long, TrialView> trials;
  long sim_dropped = -1;  // frames the drives dropped on purpose (their own count)
  std::string out_dir;
};

std::vector<CsvRow> read_trials_csv(const std::string& path) {
  std::vector<CsvRow> out;
  std::istringstream in(test::slurp(path));
  std::string line;
  std::getline(in, line);  // header: trial,method,axis,mae,learned,overruns,solve_ms,predictor
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream s(line);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    if (f.size() < 6) continue;
    CsvRow r;
    r.trial = std::stol(f[0]);
    r.axis = f[2];
    r.mae = std::strtod(f[3].c_str(), nullptr);
    r.learned = f[4] == "1";
    r.overruns = std::stol(f[5]);
    out.push_back(r);
  }
  return out;
}

Summary read_summary(const std::string& log) {
  static const std::regex re(
      R"(summary: loop ([0-9]+) cycles, wake-up latency p50 ([0-9]+) us p99 ([0-9]+) us max ([0-9]+) us, .*overruns ([0-9]+), missing feedback ([0-9]+), rejected samples ([0-9]+), saturations ([0-9]+))");
  Summary s;
  std::smatch m;
  if (!std::regex_search(log, m, re)) return s;
  s.found = true;
  s.cycles = std::stol(m[1].str());
  s.p50_us = std::stol(m[2].str());
  s.p99_us = std::stol(m[3].str());
  s.max_us = std::stol(m[4].str());
  s.overruns = std::stol(m[5].str());
  s.missing = std::stol(m[6].str());
  s.rejected = std::stol(m[7].str());
  s.saturations = std::stol(m[8].str());
  return s;
}

std::map<long, TrialView> read_monitor(const std::string& text) {
  std::map<long, TrialView> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) continue;  // a last line cut short by the end of the process
    const std::string topic = j.value("topic", "");
    const long trial = j.value("trial", -1L);
    if (trial < 0) continue;
    if (topic == "akfilc/trial_status") out[trial].axis[j.value("axis", "")] = j;
    // The first loop_stats of a trial is the one written as its status went out; later periodic
    // ones repeat the same window.
    if (topic == "akfilc/loop_stats" && !out[trial].window.is_object())
      out[trial].window = j["last_trial"];
  }
  return out;
}

/// config/vcan.yaml for this test: its own state folder, DDS domain and trial count.
std::string vcan_config(const std::string& dir, const std::string& state, int trials, int domain,
                        test::Replacements extra = {}) {
  test::Replacements r{
      {"state_dir: out/state-vcan", "state_dir: " + state},
      {"trials: 50", "trials: " + std::to_string(trials)},
      {"domain_id: 0", "domain_id: " + std::to_string(domain)},
      {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")},
      {"cpu: -1 ", "cpu: 0 "}};  // the loop beside the drives (see the top of the file)
  r.insert(r.end(), extra.begin(), extra.end());
  return test::derived_config(dir, "vcan.yaml", "config/vcan.yaml", r);
}

/// Runs akf-ilc-drive-sim (with `sim_flags`), akf-ilc-monitor --json and akf-ilcd `cfg` until
/// the daemon exits; collects everything. Artifacts: <artifacts>/<name>-*.
DaemonRun run_daemon(const std::string& name, const std::string& dir, const std::string& cfg,
                     int domain, const std::vector<std::string>& sim_flags, double timeout_s) {
  DaemonRun run;
  std::filesystem::create_directories(AKFILC_ARTIFACT_DIR);
  const std::string art = std::string(AKFILC_ARTIFACT_DIR) + "/" + name;
  run.out_dir = dir + "/out-" + name;
  std::vector<std::string> sim_args{"chrt",
                                    "-f",
                                    "79",  // config/vcan.yaml: realtime.priority 80
                                    "taskset",
                                    "-c",
                                    "0",
                                    AKFILC_DRIVE_SIM_PATH,
                                    test::source_path("config/drive-sim.yaml"),
                                    "--interface",
                                    kInterface};
  sim_args.insert(sim_args.end(), sim_flags.begin(), sim_flags.end());
  Process sim(sim_args, art + "-drive-sim.log", "");
  if (!sim.started()) return run;
  const std::string xml = test::source_path("config/dds/loopback.xml");
  Process monitor({AKFILC_MONITOR_PATH, "--domain", std::to_string(domain), "--dds-config", xml,
                   "--machine", kMachine, "--json"},
                  art + "-monitor.json", dir + "/" + name + "-monitor.err");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the drives are on the bus
  Process d({AKFILC_DAEMON_PATH, cfg, "--out", run.out_dir}, dir + "/" + name + ".out",
            art + "-akf-ilcd.log");
  run.status = d.wait(timeout_s);
  if (run.status.timed_out) d.kill9();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last statuses arrive
  monitor.signal(SIGTERM);
  monitor.wait(10.0);
  sim.signal(SIGTERM);
  sim.wait(10.0);
  run.log = d.err();
  run.sim_out = sim.out();
  run.lines = test::trial_lines(run.log);
  run.csv = read_trials_csv(run.out_dir + "/trials.csv");
  run.summary = read_summary(run.log);
  run.trials = read_monitor(monitor.out());
  static const std::regex dropped(R"(([0-9]+) dropped on purpose)");
  std::smatch m;
  if (std::regex_search(run.sim_out, m, dropped)) run.sim_dropped = std::stol(m[1].str());
  return run;
}

void print_summary(const char* what, const DaemonRun& r) {
  const Summary& s = r.summary;
  std::printf(
      "%s: %ld cycles, wake-up p50 %ld us p99 %ld us max %ld us, overruns %ld (%.2f %%), missing "
      "%ld, rejected %ld, saturations %ld; the drives dropped %ld frames on purpose\n",
      what, s.cycles, s.p50_us, s.p99_us, s.max_us, s.overruns,
      100.0 * static_cast<double>(s.overruns) / static_cast<double>(std::max(s.cycles, 1L)),
      s.missing, s.rejected, s.saturations, r.sim_dropped);
}

void print_trials(const DaemonRun& r) {
  for (const auto& [trial, v] : r.trials) {
    const auto learned = [&](const char* a) {
      const auto it = v.axis.find(a);
      return it == v.axis.end() ? -1 : (it->second.value("learned", false) ? 1 : 0);
    };
    std::printf("  trial %2ld: bad X %ld Y %ld (window: missing %ld rejected %ld), learned %d/%d\n",
                trial, v.bad("X"), v.bad("Y"), v.window_missing(), v.window_rejected(),
                learned("X"), learned("Y"));
  }
}

/// Every trial first..first+n-1 has a row per axis in trials.csv, in order.
void expect_every_trial_in_csv(const DaemonRun& r, long first, long n) {
  ASSERT_EQ(r.csv.size(), static_cast<std::size_t>(2 * n))
      << test::slurp(r.out_dir + "/trials.csv");
  for (long i = 0; i < n; ++i) {
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i)].trial, first + i);
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i)].axis, "X");
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i + 1)].trial, first + i);
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i + 1)].axis, "Y");
  }
}

bool have_vcan() {
  return std::filesystem::exists(std::string("/sys/class/net/") + kInterface);
}

}  // namespace

// 1 % of the drives' frames lost (akf-ilc-drive-sim --drop 0.01), 12 trials: the loop keeps its
// period, every trial is reported and learned from (about 2 of 201 samples per axis lost, far
// under max_bad_fraction 5 %), every lost sample is counted as missing and none as rejected, and
// the steady-state error (mean MAE of trials 7-11, after the predictor has taken over at trial
// 5-6) stays within 2x of the lossless run's. The lossless run is the offline experiment of the
// same plants and seed: over the bus without loss the trials are bit for bit the offline ones
// (tests/drive, DaemonOverVcan).
//
// Before the controller bridged the learning error over missing samples (b99cbdc) this failed in
// the VM: 5 samples of X lost in trial 0 were learned as e = 0, trial 1 moved the axis by up to
// 0.15 m there within a few samples, those samples were rejected as impossible jumps, learned as 0
// again, and the gap stayed: 10 rejected samples in every trial, trials 1-11 all "not learned",
// MAE 41x (X) and 73x (Y) the lossless run's. With the bridge: 0 rejected, all learned, 0.98x and
// 1.06x.
//
// heartbeat_timeout: the shipped 0.25 s tolerates one lost heartbeat of 0.1 s, not two in a row;
// at 1 % that is a heartbeat fault every ~500 s on average (1e-4 per heartbeat and node), a 5 %
// chance in this run. 0.45 s tolerates three in a row.
TEST(DaemonLossOverVcan, OnePercentLossKeepsThePeriodLearnsEveryTrialWithinTwiceTheLosslessError) {
  ASSERT_TRUE(have_vcan()) << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kTrials = 12;
  constexpr int kDomain = 151;
  const std::string dir = test::fresh_dir("hil_loss1");
  const std::string cfg = vcan_config(dir, dir + "/state", kTrials, kDomain,
                                      {{"heartbeat_timeout: 0.25", "heartbeat_timeout: 0.45"}});
  const DaemonRun r = run_daemon("loss-1pct", dir, cfg, kDomain, {"--drop", "0.01"}, 120.0);
  ASSERT_TRUE(r.status.exited && r.status.code == 0) << test::describe(r.status) << "\n" << r.log;
  EXPECT_NE(r.log.find("bus: SocketCAN vcan0"), std::string::npos) << r.log;
  ASSERT_TRUE(r.summary.found) << r.log;
  print_summary("1 % loss", r);
  print_trials(r);

  // Every trial reported, in trials.csv and the log, and learned from.
  expect_every_trial_in_csv(r, 0, kTrials);
  ASSERT_EQ(r.lines.size(), static_cast<std::size_t>(kTrials)) << r.log;
  int not_learned = 0;
  for (const auto& l : r.lines) not_learned += l.learned ? 0 : 1;
  // 1 % loss alone refuses a trial with a chance of 1e-5 (more than 10 of 201 lost); a VM stall
  // of ~100 ms loses 10 samples on its own: allow one such trial.
  EXPECT_LE(not_learned, 1) << r.log;

  // The loop kept its period: one tick per sample, and overruns as rare as the VM's stalls make
  // them without any loss (4.6 % of the cycles of the glitch run on a loaded host, 0 % quiet).
  const double overrun_pct =
      100.0 * static_cast<double>(r.summary.overruns) / static_cast<double>(r.summary.cycles);
  EXPECT_LT(overrun_pct, 5.0);
  EXPECT_GE(r.summary.cycles, static_cast<long>(kTrials) * (kSamples + 1));
  RecordProperty("overruns", std::to_string(r.summary.overruns));
  RecordProperty("cycles", std::to_string(r.summary.cycles));

  // Every lost sample counted as missing: the drives' own count of the frames they dropped (about
  // 9 in 10 of them TPDO1, the rest heartbeats) against the daemon's missing feedback; what is
  // missing beyond is the VM's.
  const long samples = kTrials * 2L * (kSamples + 1);
  ASSERT_GT(r.sim_dropped, 0) << r.sim_out;
  EXPECT_GE(r.summary.missing, r.sim_dropped * 7 / 10) << "lost samples must be counted as missing";
  EXPECT_LE(r.summary.missing - r.sim_dropped, samples / 50) << "beyond the loss: the VM's share";
  std::printf("missing %ld of %ld samples: the drives dropped %ld frames, the VM's share %ld\n",
              r.summary.missing, samples, r.sim_dropped,
              std::max(0L, r.summary.missing - r.sim_dropped));
  // A lost sample is missing, never rejected (nor anything after it).
  EXPECT_EQ(r.summary.rejected, 0) << r.log;
  RecordProperty("missing", std::to_string(r.summary.missing));
  RecordProperty("rejected", std::to_string(r.summary.rejected));
  // Per trial (DDS): every trial's status of both axes arrived.
  for (int i = 0; i < kTrials; ++i) {
    const auto it = r.trials.find(i);
    ASSERT_NE(it, r.trials.end()) << "trial " << i << " missing on DDS";
    EXPECT_GE(it->second.bad("X"), 0) << "trial " << i;
    EXPECT_GE(it->second.bad("Y"), 0) << "trial " << i;
  }

  // The steady-state error against the lossless (offline) run.
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    double off = 0.0, got = 0.0;
    int n = 0;
    for (int i = kTrials - 5; i < kTrials; ++i) {
      off += offline.trials[static_cast<std::size_t>(i)][j].mae;
      const double m = r.lines[static_cast<std::size_t>(i)].mae[j];
      if (std::isfinite(m)) {
        got += m;
        ++n;
      }
    }
    off /= 5.0;
    ASSERT_GT(n, 0);
    got /= n;
    std::printf(
        "axis %zu: mean MAE of trials %d-%d with 1 %% loss over vcan %.3e, lossless (offline) "
        "%.3e: %.2fx\n",
        j, kTrials - 5, kTrials - 1, got, off, got / off);
    RecordProperty("mae_ratio_axis" + std::to_string(j), std::to_string(got / off));
    EXPECT_LT(got, 2.0 * off) << "axis " << j;
  }
}

// 10 % loss: about 20 of 201 samples per axis and trial are missing, beyond max_bad_fraction
// (config/vcan.yaml: trial.max_bad_fraction 0.05, i.e. at most 10 bad samples). First two lossless
// trials (learned; the state file then holds a learned input), then three with 10 % loss resumed
// from it: every one is reported, "not learned", the state file's next_trial advances to 5 and
// everything learned (input, filter, state filter, predictor) is bit for bit what the lossless run
// left; no fault, exit 0.
//
// heartbeat_timeout: at 10 % two lost heartbeats in a row (1 % per heartbeat and node) would fault
// the shipped 0.25 s about every 5 s; 1 s tolerates nine in a row.
TEST(DaemonLossOverVcan, TenPercentLossTrialsAreNotLearnedAndTheLearnedStateStaysAsItWas) {
  ASSERT_TRUE(have_vcan()) << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kDomain = 152;
  const std::string dir = test::fresh_dir("hil_loss10");
  const std::string state = dir + "/state";
  const test::Replacements hb{{"heartbeat_timeout: 0.25", "heartbeat_timeout: 1.0"}};
  const std::string cfg_a = vcan_config(dir, state, 2, kDomain, hb);
  const DaemonRun a = run_daemon("loss-10pct-before", dir, cfg_a, kDomain, {}, 60.0);
  ASSERT_TRUE(a.status.exited && a.status.code == 0) << test::describe(a.status) << "\n" << a.log;
  ASSERT_EQ(a.lines.size(), 2U) << a.log;
  const auto hash = daemon::learning_hash(daemon::load_daemon_config(cfg_a));
  const auto before = persistence::load_state(state, hash);
  ASSERT_EQ(before.status, persistence::LoadStatus::loaded) << before.message;
  ASSERT_EQ(before.state.next_trial, 2);

  // The same configuration but for the trial count (not in the learning hash): resume at trial 2.
  std::filesystem::rename(cfg_a, dir + "/vcan-before.yaml");
  const std::string cfg_b = vcan_config(dir, state, 5, kDomain, hb);
  const DaemonRun b =
      run_daemon("loss-10pct", dir, cfg_b, kDomain, {"--drop", "0.10", "--first-trial", "2"}, 60.0);
  ASSERT_TRUE(b.status.exited && b.status.code == 0)
      << "no fault at 10 % loss: " << test::describe(b.status) << "\n"
      << b.log;
  ASSERT_TRUE(b.summary.found) << b.log;
  print_summary("10 % loss", b);
  print_trials(b);
  const auto resumed = test::resumed_at(b.log);
  ASSERT_TRUE(resumed.has_value()) << b.log;
  EXPECT_EQ(*resumed, 2);

  // Every trial accounted for, none learned, each named in the log.
  expect_every_trial_in_csv(b, 2, 3);
  for (const auto& row : b.csv)
    EXPECT_FALSE(row.learned) << "trial " << row.trial << " axis " << row.axis << " learned";
  ASSERT_EQ(b.lines.size(), 3U) << b.log;
  for (const auto& l : b.lines) {
    EXPECT_FALSE(l.learned) << "trial " << l.trial;
    EXPECT_NE(b.log.find("trial " + std::to_string(l.trial) +
                         " had too many missing or rejected samples: not learned from"),
              std::string::npos)
        << l.trial << "\n"
        << b.log;
  }
  // Missing counted: about 10 % of 3 x 2 x 201 = 121 (binomial: 95..149 at 99 %).
  const long expected = 3 * 2 * (kSamples + 1) / 10;
  EXPECT_GE(b.summary.missing, expected * 6 / 10);
  EXPECT_LE(b.summary.missing, expected * 2);
  EXPECT_LT(100.0 * static_cast<double>(b.summary.overruns) / static_cast<double>(b.summary.cycles),
            5.0);  // the VM's own, as in the 1 % test
  RecordProperty("missing", std::to_string(b.summary.missing));
  for (int i = 2; i < 5; ++i) {
    const auto it = b.trials.find(i);
    ASSERT_NE(it, b.trials.end()) << "trial " << i << " missing on DDS";
    // More than 5 % of 201 samples bad on at least one axis: that is why it was not learned.
    EXPECT_GT(std::max(it->second.bad("X"), it->second.bad("Y")), 10) << "trial " << i;
  }

  // The learned state: next_trial advanced, everything learned unchanged (bit for bit).
  const auto after = persistence::load_state(state, hash);
  ASSERT_EQ(after.status, persistence::LoadStatus::loaded) << after.message;
  EXPECT_EQ(after.state.next_trial, 5);
  ASSERT_EQ(after.state.axes.size(), before.state.axes.size());
  std::size_t compared = 0;
  for (std::size_t j = 0; j < after.state.axes.size(); ++j) {
    const auto& x = before.state.axes[j];
    const auto& y = after.state.axes[j];
    EXPECT_EQ(x.name, y.name);
    ASSERT_EQ(x.arrays.size(), y.arrays.size()) << x.name;
    for (const auto& [key, values] : x.arrays) {
      EXPECT_EQ(y.get(key), values) << x.name << " " << key << " changed by a trial not learned";
      ++compared;
    }
    EXPECT_FALSE(x.get("input").empty());
  }
  std::printf("10 %% loss: next_trial 2 -> %lld, %zu learned arrays unchanged\n",
              static_cast<long long>(after.state.next_trial), compared);
}

// Glitched positions over the bus (akf-ilc-drive-sim --glitch / --glitch-jump) on axis X: INT32_MAX
// in trial 1, INT32_MIN in trial 2, an impossible jump (+5 cm, five times max_step, no encoder
// extreme) in trial 3, each at sample 50; and all three in the last trial 4 (samples 50, 100,
// 150), whose recorded trace traces.csv shows. Each is rejected and counted (the loop window of its
// trial has at least as many rejected samples as glitches), held at the last good value in the
// record, never learned from: its trial is learned (1 bad sample of 201), nothing saturates (an
// INT32 extreme learned from asks for a command far beyond u_max), and the trial after each has
// the lossless run's error, mean and largest (a jump learned from would put a notch of its own into
// the next trial). No fault, exit 0.

TEST(DaemonLossOverVcan, GlitchedPositionsAreRejectedCountedAndNeverLearnedFrom) {
  ASSERT_TRUE(have_vcan()) << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kTrials = 5;
  constexpr int kDomain = 153;
  const std::string dir = test::fresh_dir("hil_glitch");
  const std::string cfg = vcan_config(dir, dir + "/state", kTrials, kDomain);
  std::vector<std::string> flags;
  for (const char* g :
       {"1,50,2147483647", "2,50,-2147483648", "4,50,2147483647", "4,100,-2147483648"}) {
    flags.insert(flags.end(), {"--glitch", g});
  }
  for (const char* g : {"3,50,50000", "4,150,50000"})
    flags.insert(flags.end(), {"--glitch-jump", g});
  const DaemonRun r = run_daemon("glitch", dir, cfg, kDomain, flags, 90.0);
  ASSERT_TRUE(r.status.exited && r.status.code == 0) << test::describe(r.status) << "\n" << r.log;
  EXPECT_EQ(r.log.find("Fault"), std::string::npos) << r.log;
  ASSERT_TRUE(r.summary.found) << r.log;
  print_summary("glitches", r);
  print_trials(r);
  expect_every_trial_in_csv(r, 0, kTrials);
  ASSERT_EQ(r.lines.size(), static_cast<std::size_t>(kTrials)) << r.log;

  // Rejected and counted: 6 glitches in all; per trial at least as many as it had.
  EXPECT_GE(r.summary.rejected, 6) << r.log;
  RecordProperty("rejected", std::to_string(r.summary.rejected));
  const int per_trial[kTrials] = {0, 1, 1, 1, 3};
  for (int i = 1; i < kTrials; ++i) {
    const auto it = r.trials.find(i);
    ASSERT_NE(it, r.trials.end()) << "trial " << i << " missing on DDS";
    EXPECT_GE(it->second.window_rejected(), per_trial[i]) << "trial " << i;
    EXPECT_GE(it->second.bad("X"), per_trial[i]) << "trial " << i;
    // Learned: a few bad samples are far under max_bad_fraction.
    EXPECT_TRUE(r.lines[static_cast<std::size_t>(i)].learned) << "trial " << i << "\n" << r.log;
  }
  // Never learned from: no command was clamped, and each trial after a glitch has the lossless
  // run's error.
  EXPECT_EQ(r.summary.saturations, 0) << r.log;
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (int i = 2; i < kTrials; ++i) {
    const auto& rec = offline.trials[static_cast<std::size_t>(i)][0];
    const double got = r.lines[static_cast<std::size_t>(i)].mae[0];
    const auto it = r.trials.find(i);
    ASSERT_TRUE(it != r.trials.end() && it->second.axis.count("X") != 0) << "trial " << i;
    // The largest error over the valid samples: a notch planned from a glitch would be in it.
    const double max_error = it->second.axis.at("X").value("max_error", 1e9);
    std::printf(
        "trial %d X (after a glitch in trial %d): MAE %.3e, max %.3e; lossless (offline) MAE "
        "%.3e, max %.3e\n",
        i, i - 1, got, max_error, rec.mae, rec.max_abs);
    EXPECT_LT(got, 2.0 * rec.mae) << "trial " << i;
    EXPECT_LT(max_error, 2.0 * rec.max_abs) << "trial " << i;
  }

  // The last trial's record: at each glitched sample the last good value is held, not the glitch.
  std::map<int, double> y;
  {
    std::istringstream in(test::slurp(r.out_dir + "/traces.csv"));
    std::string line;
    std::getline(in, line);  // method,axis,k,r,y,y_true,y_filtered,u
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      if (f.size() >= 5 && f[1] == "X") y[std::stoi(f[2])] = std::strtod(f[4].c_str(), nullptr);
    }
  }
  ASSERT_EQ(y.size(), static_cast<std::size_t>(kSamples + 1)) << r.out_dir << "/traces.csv";
  for (const int k : {50, 100, 150}) {
    EXPECT_EQ(y[k], y[k - 1]) << "sample " << k << ": the record holds the last good value";
    EXPECT_NE(y[k + 1], y[k]) << "sample " << k + 1 << " is valid again";
  }
  for (const auto& [k, v] : y) EXPECT_LT(std::abs(v), 1.0) << "sample " << k;
}

// The issue-6 finding of rejected samples under load, over vcan: 4 samples lost in a row in trial
// 0 (akf-ilc-drive-sim --lose 0,60,4), where the error is large (u_0 = 0, X is ~0.15 m off), must
// not turn into rejected samples in the trials after, nor cost learning anything. Before the
// controller bridged the learning error over missing samples (b99cbdc), the norm-optimal update
// took e = 0 for "on the reference" and planned trial 1 to stay where trial 0 was at those
// samples; the axis really did (an excursion of up to 0.15 m within a few samples), the jump check
// rejected them, they were learned as e = 0 again, and the gap was locked in: 12 rejected samples
// in every later trial after 6 lost, each of those trials "not learned", learning stopped for
// good. Under load the same came from a VM or scheduling stall in trial 0.
TEST(DaemonLossOverVcan, ALostBurstInTrialZeroIsNotLockedInAsRejectedSamples) {
  ASSERT_TRUE(have_vcan()) << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kTrials = 6;
  constexpr int kDomain = 154;
  const std::string dir = test::fresh_dir("hil_burst");
  const std::string cfg = vcan_config(dir, dir + "/state", kTrials, kDomain);
  const DaemonRun r = run_daemon("burst", dir, cfg, kDomain, {"--lose", "0,60,4"}, 90.0);
  ASSERT_TRUE(r.status.exited && r.status.code == 0) << test::describe(r.status) << "\n" << r.log;
  ASSERT_TRUE(r.summary.found) << r.log;
  print_summary("4 samples lost in trial 0", r);
  print_trials(r);
  ASSERT_EQ(r.lines.size(), static_cast<std::size_t>(kTrials)) << r.log;
  long rejected_after = 0;
  for (int i = 1; i < kTrials; ++i) {
    const auto it = r.trials.find(i);
    ASSERT_NE(it, r.trials.end()) << "trial " << i;
    rejected_after += std::max(0L, it->second.window_rejected());
    EXPECT_TRUE(r.lines[static_cast<std::size_t>(i)].learned) << "trial " << i;
  }
  EXPECT_EQ(rejected_after, 0) << "rejected samples in trials 1.." << kTrials - 1;
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  const double got = r.lines.back().mae[0];
  const double off = offline.trials.back()[0].mae;
  std::printf("last trial X: MAE %.3e, lossless (offline) %.3e: %.2fx\n", got, off, got / off);
  EXPECT_LT(got, 2.0 * off);
}

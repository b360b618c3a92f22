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
// was injected. What a stall still costs is judged by what the same run measured: a reply the
// loop did not have in time arrives later and is counted (late replies), and cyclictest beside
// the loop on vCPU 0 counts the stalls that the loop's overruns are compared with.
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

#include "hil_checks.hpp"
#include "loss_hil_harness.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/experiment/runner.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using namespace akfilc::test::loss_hil;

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
  // 1 % loss alone refuses a trial with a chance of 1e-5 (more than 10 of 201 lost); beyond it,
  // only late replies the run counted may (no fixed allowance for the VM).
  for (const auto& l : r.lines) expect_learned_unless_late(r, l.trial);

  // The loop kept its period: one tick per sample, overruns no more than the VM's stalls explain.
  expect_overruns_within_the_floor(r);
  EXPECT_GE(r.summary.cycles, static_cast<long>(kTrials) * (kSamples + 1));
  RecordProperty("overruns", std::to_string(r.summary.overruns));
  RecordProperty("cycles", std::to_string(r.summary.cycles));

  // Every lost sample counted as missing: the drives' own count of the frames they dropped (about
  // 9 in 10 of them TPDO1, the rest heartbeats) against the daemon's missing feedback; what is
  // missing beyond is the VM's, and each such reply was counted late.
  const long samples = kTrials * 2L * (kSamples + 1);
  ASSERT_GT(r.sim_dropped, 0) << r.sim_out;
  EXPECT_GE(r.summary.missing, r.sim_dropped * 7 / 10) << "lost samples must be counted as missing";
  expect_missing_explained(r);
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

  // The steady-state error against the lossless (offline) run after as many learned trials.
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  for (std::size_t j = 0; j < 2; ++j) {
    const auto c = test::compare_with_offline(r.lines, offline, j, 5);
    ASSERT_GT(c.trials, 0) << "axis " << j;
    std::printf(
        "axis %zu: mean MAE of trials %d-%d with 1 %% loss over vcan %.3e, lossless (offline) "
        "%.3e: %.2fx\n",
        j, kTrials - 5, kTrials - 1, c.daemon, c.offline, c.daemon / c.offline);
    RecordProperty("mae_ratio_axis" + std::to_string(j), std::to_string(c.daemon / c.offline));
    EXPECT_LT(c.daemon, 2.0 * c.offline) << "axis " << j;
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
// the shipped 0.25 s about every 5 s; 1 s tolerates nine in a row. sdo_retries: the drives'
// SDO answers are lost at 10 % too; with the default three attempts one of the bring-up's 60-80
// transfers fails (a bring-up Fault) some 6-8 % of the time, with six about 1e-4.
TEST(DaemonLossOverVcan, TenPercentLossTrialsAreNotLearnedAndTheLearnedStateStaysAsItWas) {
  ASSERT_TRUE(have_vcan()) << kInterface << " is missing: run this test through tools/vcan-vm";
  constexpr int kDomain = 152;
  const std::string dir = test::fresh_dir("hil_loss10");
  const std::string state = dir + "/state";
  const test::Replacements hb{
      {"heartbeat_timeout: 0.25", "sdo_retries: 5\n  heartbeat_timeout: 1.0"}};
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
  expect_missing_explained(b);
  expect_overruns_within_the_floor(b);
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

namespace {

// Axis X's recorded y per sample of the last trial (traces.csv of the run's output).
std::map<int, double> recorded_x(const std::string& traces_csv) {
  std::map<int, double> y;
  std::istringstream in(test::slurp(traces_csv));
  std::string line;
  std::getline(in, line);  // method,axis,k,r,y,y_true,y_filtered,u
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() >= 5 && f[1] == "X") y[std::stoi(f[2])] = std::strtod(f[4].c_str(), nullptr);
  }
  return y;
}

}  // namespace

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
    expect_learned_unless_late(r, i);
  }
  // Never learned from: no command was clamped, and each trial after a glitch has the lossless
  // run's error.
  EXPECT_EQ(r.summary.saturations, 0) << r.log;
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  // Against the offline trial after as many updates (a trial a VM stall cost is not learned).
  const auto twin = test::offline_counterparts(r.lines);
  for (int i = 2; i < kTrials; ++i) {
    const auto& rec = offline.trials[twin[static_cast<std::size_t>(i)]][0];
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
  std::map<int, double> y = recorded_x(r.out_dir + "/traces.csv");
  ASSERT_EQ(y.size(), static_cast<std::size_t>(kSamples + 1)) << r.out_dir << "/traces.csv";
  // The sample after a glitch is valid again; in a run with late replies it may itself be one
  // (missing, held too): then the record resumes within 10 samples (a longer hold is more than
  // max_bad_fraction, judged above).
  const int resume_within = r.summary.late > 0 ? 10 : 1;
  for (const int k : {50, 100, 150}) {
    EXPECT_EQ(y[k], y[k - 1]) << "sample " << k << ": the record holds the last good value";
    int held = 1;
    while (held < resume_within && y[k + held] == y[k]) ++held;
    EXPECT_NE(y[k + held], y[k]) << "sample " << k + held << " is valid again";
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
    expect_learned_unless_late(r, i);
  }
  EXPECT_EQ(rejected_after, 0) << "rejected samples in trials 1.." << kTrials - 1;
  Scenario s = builtin_scenario("paper");
  s.trials = kTrials;
  const MethodRun offline = run_method(s, Method::akf_auto);
  const double got = r.lines.back().mae[0];
  const double off = offline.trials[test::offline_counterparts(r.lines).back()][0].mae;
  std::printf("last trial X: MAE %.3e, lossless (offline) %.3e: %.2fx\n", got, off, got / off);
  EXPECT_LT(got, 2.0 * off);
}

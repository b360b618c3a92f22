#pragma once
// The harness of the frame-loss and glitch tests over vcan (daemon_loss_hil_test.cpp): runs
// akf-ilc-drive-sim, akf-ilc-monitor --json, cyclictest and akf-ilcd, and reads back what each
// run left (the daemon's log and summary, trials.csv, the monitor's JSON, the drives' drops), and
// the checks whose allowances come from what the same run measured.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <signal.h>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../support/cyclictest.hpp"
#include "process_harness.hpp"

namespace akfilc::test::loss_hil {

using test::Process;

inline const char* kInterface = "vcan0";
inline const char* kMachine = "gantry-vcan";
inline constexpr int kSamples = 200;  // config/vcan.yaml's N: y(0..N) is 201 samples per axis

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
       saturations = 0, late = 0;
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
  test::Cyclic floor;  // cyclictest beside the loop for the daemon's run
};

inline std::vector<CsvRow> read_trials_csv(const std::string& path) {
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

inline Summary read_summary(const std::string& log) {
  static const std::regex re(
      R"(summary: loop ([0-9]+) cycles, wake-up latency p50 ([0-9]+) us p99 ([0-9]+) us max ([0-9]+) us, .*overruns ([0-9]+), missing feedback ([0-9]+), rejected samples ([0-9]+), saturations ([0-9]+), .*late replies ([0-9]+))");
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
  s.late = std::stol(m[9].str());
  return s;
}

inline std::map<long, TrialView> read_monitor(const std::string& text) {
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
inline std::string vcan_config(const std::string& dir, const std::string& state, int trials,
                               int domain, test::Replacements extra = {}) {
  test::Replacements r{
      {"state_dir: out/state-vcan", "state_dir: " + state},
      {"trials: 50", "trials: " + std::to_string(trials)},
      {"domain_id: 0", "domain_id: " + std::to_string(domain)},
      {"config: dds/loopback.xml", "config: " + test::source_path("config/dds/loopback.xml")},
      {"cpu: -1 ", "cpu: 0 "}};  // the loop beside the drives (see the top of the file)
  // None of these tests is about the heartbeat: 1 s, unless a test sets its own, so that a VM
  // stall of the drives' heartbeat past the shipped 0.25 s cannot end a run in a fault.
  const bool own_heartbeat = std::any_of(extra.begin(), extra.end(), [](const auto& e) {
    return e.first.rfind("heartbeat_timeout:", 0) == 0;
  });
  if (!own_heartbeat) r.push_back({"heartbeat_timeout: 0.25", "heartbeat_timeout: 1.0"});
  r.insert(r.end(), extra.begin(), extra.end());
  return test::derived_config(dir, "vcan.yaml", "config/vcan.yaml", r);
}

/// Runs akf-ilc-drive-sim (with `sim_flags`), akf-ilc-monitor --json and akf-ilcd `cfg` until
/// the daemon exits; collects everything. Artifacts: <artifacts>/<name>-*.
inline DaemonRun run_daemon(const std::string& name, const std::string& dir, const std::string& cfg,
                            int domain, const std::vector<std::string>& sim_flags,
                            double timeout_s) {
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
  // The floor: at the loop's period and priority on its CPU, stalls of half a period or more.
  const std::string hist = dir + "/" + name + "-cyclictest.hist";
  Process cyclic(test::cyclictest_command(80, 10000, 0, 0, hist), dir + "/" + name + "-cyc.out",
                 "");
  Process d({AKFILC_DAEMON_PATH, cfg, "--out", run.out_dir}, dir + "/" + name + ".out",
            art + "-akf-ilcd.log");
  run.status = d.wait(timeout_s);
  if (run.status.timed_out) d.kill9();
  cyclic.signal(SIGINT);
  cyclic.wait(10.0);
  run.floor = test::read_cyclictest_histogram(hist, 5000);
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

inline void print_summary(const char* what, const DaemonRun& r) {
  const Summary& s = r.summary;
  std::printf(
      "%s: %ld cycles, wake-up p50 %ld us p99 %ld us max %ld us, overruns %ld (%.2f %%), missing "
      "%ld, rejected %ld, saturations %ld, late replies %ld; the drives dropped %ld frames on "
      "purpose; cyclictest beside: %llu wake-ups, %llu at least 5 ms late, max %.0f us\n",
      what, s.cycles, s.p50_us, s.p99_us, s.max_us, s.overruns,
      100.0 * static_cast<double>(s.overruns) / static_cast<double>(std::max(s.cycles, 1L)),
      s.missing, s.rejected, s.saturations, s.late, r.sim_dropped,
      static_cast<unsigned long long>(r.floor.samples),
      static_cast<unsigned long long>(r.floor.late), r.floor.max_us);
}

/// The loop kept its period as well as the machine let it: an overrun needs a stall of about a
/// period, which cyclictest at the same period, priority and CPU sees as a wake-up at least half
/// a period late. Twice its count and ten more: the two wake at independent phases of a stall.
inline void expect_overruns_within_the_floor(const DaemonRun& r) {
  ASSERT_TRUE(r.floor.ok) << r.floor.why;
  EXPECT_GT(r.floor.samples, static_cast<std::uint64_t>(r.summary.cycles / 2))
      << "cyclictest ran for the daemon's run";
  EXPECT_LE(static_cast<std::uint64_t>(r.summary.overruns), 2 * r.floor.late + 10)
      << "loop overruns against cyclictest's " << r.floor.late << " stalls";
}

/// Trial `i` learned, or refused for what the run measured: more than 10 bad samples of an axis
/// (max_bad_fraction 5 % of 201) with late replies in the run to have made them (a VM stall longer
/// than a period loses the replies the drives could not send in time).
inline void expect_learned_unless_late(const DaemonRun& r, long i) {
  const auto line = std::find_if(r.lines.begin(), r.lines.end(),
                                 [i](const test::TrialLine& l) { return l.trial == i; });
  ASSERT_NE(line, r.lines.end()) << "trial " << i << " not reported";
  if (line->learned) return;
  const auto it = r.trials.find(i);
  ASSERT_NE(it, r.trials.end()) << "trial " << i << " missing on DDS";
  EXPECT_GT(std::max(it->second.bad("X"), it->second.bad("Y")), 10)
      << "trial " << i << " not learned without cause";
  EXPECT_GT(r.summary.late, 0) << "trial " << i << " refused, yet no reply came late";
}

/// Every missing sample is one the drives dropped or a reply that came after its tick (which the
/// daemon counted when it arrived): none is lost otherwise. Only a late y(N) is not counted late,
/// no SYNC following it: one per axis and trial more.
inline void expect_missing_explained(const DaemonRun& r) {
  const long last_samples = 2L * static_cast<long>(r.lines.size());
  EXPECT_LE(r.summary.missing, std::max(r.sim_dropped, 0L) + r.summary.late + last_samples)
      << "missing beyond the drives' drops and the late replies";
}

inline void print_trials(const DaemonRun& r) {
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
inline void expect_every_trial_in_csv(const DaemonRun& r, long first, long n) {
  ASSERT_EQ(r.csv.size(), static_cast<std::size_t>(2 * n))
      << test::slurp(r.out_dir + "/trials.csv");
  for (long i = 0; i < n; ++i) {
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i)].trial, first + i);
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i)].axis, "X");
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i + 1)].trial, first + i);
    EXPECT_EQ(r.csv[static_cast<std::size_t>(2 * i + 1)].axis, "Y");
  }
}

inline bool have_vcan() {
  return std::filesystem::exists(std::string("/sys/class/net/") + kInterface);
}

}  // namespace akfilc::test::loss_hil

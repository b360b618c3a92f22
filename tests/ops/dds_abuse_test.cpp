// DDS abuse against the real akf-ilcd (label dds; the reliability issue: "DDS: no monitor at all,
// a monitor that stops reading, a flood of commands: the loop's timing and the daemon are
// unaffected"; "malformed DDS commands: rejected and counted, never a crash").
//
// Each test runs two daemons side by side, at the shipped 100 Hz with N = 50 (0.5 s a trial) and
// the in-process simulated drives: a reference and the one abused. Side by side rather than one
// after the other so that both see the same load from the rest of this 2-core machine; what is
// compared is what a user would notice: every trial run, reported and persisted, the same errors
// (bit for bit as long as neither run missed a feedback sample: the plants and the learning are
// deterministic then), no more overruns or missing feedback, a wake-up p99 within a sanity bound
// of the reference (timing belongs in benchmarks, not unit tests; the bounds are measured, see
// expect_loop_as_in), the same time to exit. Plus today's monitor against an older daemon's
// loop statistics. Domains 109..112 and 116 (tests/ops's), loopback only.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <signal.h>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "../support/sanitizer.hpp"
#include "ops_harness.hpp"
#include <akfilc/dds/domain.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using nlohmann::json;
using test::Process;

namespace {

constexpr int kTrials = 12;

/// config/default.yaml at its 100 Hz with N = 50 (see test::ops_config), `trials`, exiting when
/// done; DDS on `domain` (traces on, as shipped), or off when domain < 0.
std::string loop_config(const std::string& dir, int domain, int trials) {
  test::Replacements extra{{"period: 0.002 ", "period: 0.01 "},
                           {"when_done: idle", "when_done: exit"}};
  if (domain < 0)
    extra.push_back(
        {"enabled: true                    # false: no DDS", "enabled: false # no DDS"});
  return test::ops_config(dir, std::max(domain, 0), trials, extra);
}

/// The daemon's machine-readable line at exit (--loopstats): LOOPSTATS cycles=.. p50_us=..
/// p99_us=.. ...
struct LoopLine {
  long cycles = -1, overruns = -1, missing = -1;
  double p50_us = -1, p99_us = -1, max_us = -1;
};

std::optional<LoopLine> loop_line(const std::string& out) {
  static const std::regex re(
      R"(LOOPSTATS cycles=([0-9]+) p50_us=([0-9.]+) p99_us=([0-9.]+) max_us=([0-9.]+) .*overruns=([0-9]+) missing=([0-9]+))");
  std::smatch m;
  if (!std::regex_search(out, m, re)) return std::nullopt;
  LoopLine l;
  l.cycles = std::stol(m[1].str());
  l.p50_us = std::stod(m[2].str());
  l.p99_us = std::stod(m[3].str());
  l.max_us = std::stod(m[4].str());
  l.overruns = std::stol(m[5].str());
  l.missing = std::stol(m[6].str());
  return l;
}

/// The next trial of the learned state the daemon left (-1: none, or refused).
long persisted_next_trial(const std::string& state_dir) {
  const std::string bytes = test::slurp(persistence::state_path(state_dir));
  persistence::LearningState st;
  std::string err;
  if (bytes.empty() ||
      !persistence::parse_state(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
                                st, err))
    return -1;
  return st.next_trial;
}

/// One akf-ilcd for a test, with its state and --out in a directory of its own.
class DaemonRun {
 public:
  DaemonRun(const std::string& name, int domain, int trials)
      : started_(std::chrono::steady_clock::now()),
        dir_(test::fresh_dir(name)),
        p_(std::make_unique<Process>(
            std::vector<std::string>{test::kDaemon, loop_config(dir_, domain, trials), "--out",
                                     dir_ + "/out", "--loopstats"},
            dir_ + "/daemon.out", dir_ + "/daemon.err")) {}
  Process& process() { return *p_; }
  const std::string& dir() const { return dir_; }
  std::string log() const { return p_->err(); }
  /// Waits until the log reports `trial` (or the timeout).
  bool reported(long trial, double timeout_s = 30.0) {
    return test::wait_until([&] { return test::last_trial(p_->err()) >= trial; }, timeout_s, 0.01);
  }

  struct Result {
    test::ExitStatus status;
    std::optional<LoopLine> loop;
    std::vector<test::CsvTrial> csv;
    long persisted = -1;
    std::string log;
    double lifetime_s = -1.0;  ///< from its start until it was seen to have exited
  };
  /// Polls; true once the daemon has exited (its exit time noted).
  bool exited() {
    if (!exited_at_ && !p_->running()) exited_at_ = std::chrono::steady_clock::now();
    return exited_at_.has_value();
  }
  /// Waits for the daemon to exit by itself (it does after its trials).
  Result finish(double timeout_s = 40.0) {
    Result r;
    r.status = p_->wait(timeout_s);
    if (r.status.timed_out) p_->kill9();
    r.loop = loop_line(p_->out());
    r.csv = test::trials_csv(dir_ + "/out/trials.csv");
    r.persisted = persisted_next_trial(dir_ + "/state");
    r.log = p_->err();
    exited();
    if (exited_at_) r.lifetime_s = std::chrono::duration<double>(*exited_at_ - started_).count();
    return r;
  }

 private:
  std::chrono::steady_clock::time_point started_;
  std::optional<std::chrono::steady_clock::time_point> exited_at_;
  std::string dir_;
  std::unique_ptr<Process> p_;
};

/// Waits until all of `runs` have exited, noting when each did.
void await_exits(const std::vector<DaemonRun*>& runs, double timeout_s = 40.0) {
  test::wait_until(
      [&] {
        bool all = true;
        for (DaemonRun* r : runs) all = r->exited() && all;
        return all;
      },
      timeout_s, 0.002);
}

/// Exit 0 by itself, every trial of both axes reported in order, the learned state persisted at
/// the end of the last one, and nothing the DDS thread could not write.
void expect_complete(const DaemonRun::Result& r, int trials, const std::string& what) {
  EXPECT_TRUE(r.status.exited && r.status.code == 0)
      << what << ": " << test::describe(r.status) << "\n"
      << r.log;
  ASSERT_TRUE(r.loop.has_value()) << what << ": no LOOPSTATS line";
  ASSERT_EQ(r.csv.size(), 2U * static_cast<std::size_t>(trials)) << what << "\n" << r.log;
  for (std::size_t i = 0; i < r.csv.size(); ++i)
    EXPECT_EQ(r.csv[i].trial, static_cast<long>(i / 2)) << what << " row " << i;
  EXPECT_EQ(r.persisted, trials) << what << ": the state file's next trial";
  EXPECT_EQ(r.log.find("persisting the learned state failed"), std::string::npos) << r.log;
  EXPECT_EQ(r.log.find("DDS write of"), std::string::npos) << r.log;
}

/// The abused run's loop against the reference's: sanity bounds, and the numbers for the record.
/// How loose they must be was measured here: of 16 pairs of runs side by side, DDS on or off, one
/// had a p99 four times the other's, a few missed up to 20 feedback samples (3 %) in one run and
/// none in the other, and either may have an overrun or a 100 ms stall (the virtual machine's).
void expect_loop_as_in(const LoopLine& ref, const LoopLine& abused, const std::string& what) {
  const double ratio = abused.p99_us / std::max(ref.p99_us, 1.0);
  std::printf(
      "%s: wake-up p50/p99/max %.0f/%.0f/%.0f us (reference %.0f/%.0f/%.0f us), p99 ratio %.2f; "
      "overruns %ld (%ld), missing feedback %ld (%ld), cycles %ld (%ld)\n",
      what.c_str(), abused.p50_us, abused.p99_us, abused.max_us, ref.p50_us, ref.p99_us, ref.max_us,
      ratio, abused.overruns, ref.overruns, abused.missing, ref.missing, abused.cycles, ref.cycles);
  ::testing::Test::RecordProperty("p99_us", std::to_string(abused.p99_us));
  ::testing::Test::RecordProperty("p99_us_reference", std::to_string(ref.p99_us));
  ::testing::Test::RecordProperty("p99_ratio", std::to_string(ratio));
  ::testing::Test::RecordProperty("overruns", std::to_string(abused.overruns));
  ::testing::Test::RecordProperty("overruns_reference", std::to_string(ref.overruns));
  ::testing::Test::RecordProperty("missing", std::to_string(abused.missing));
  ::testing::Test::RecordProperty("missing_reference", std::to_string(ref.missing));
  EXPECT_LE(abused.p99_us, 4.0 * ref.p99_us + 1000.0) << what;
  EXPECT_LE(abused.overruns, ref.overruns + 2) << what;
  EXPECT_LE(abused.missing, ref.missing + ref.cycles / 20) << what;
  EXPECT_NEAR(static_cast<double>(abused.cycles), static_cast<double>(ref.cycles),
              0.05 * static_cast<double>(ref.cycles))
      << what;
}

/// The same trials with the same errors, bit for bit (as trials.csv has them, 10 digits): the
/// plants and the learning are deterministic as long as no feedback sample is missed. So: every
/// trial when neither run missed one; else the trials before `first_missed` (the first trial in
/// which either run missed samples, when known), and for the rest only that each axis converged
/// (to 5 % of its first trial's error): after a missed sample learning takes another path, and on
/// this machine the final error then differs up to 5x between two undisturbed runs.
void expect_same_learning(const DaemonRun::Result& ref, const DaemonRun::Result& abused,
                          const std::string& what, long first_missed = -1) {
  ASSERT_EQ(abused.csv.size(), ref.csv.size()) << what;
  ASSERT_FALSE(ref.csv.empty());
  const bool clean = ref.loop && abused.loop && ref.loop->missing == 0 && abused.loop->missing == 0;
  const long exact_until = clean ? ref.csv.back().trial + 1 : std::max(first_missed, 0L);
  for (std::size_t i = 0; i < ref.csv.size() && ref.csv[i].trial < exact_until; ++i) {
    EXPECT_EQ(abused.csv[i].axis, ref.csv[i].axis);
    EXPECT_NEAR(abused.csv[i].mae, ref.csv[i].mae, 1e-9 * ref.csv[i].mae)
        << what << ": trial " << ref.csv[i].trial << " axis " << ref.csv[i].axis;
  }
  if (clean) {
    std::printf("%s: every trial's MAE as the reference's (no sample missed in either run)\n",
                what.c_str());
    ::testing::Test::RecordProperty("mae_compared", "every trial bit for bit");
    return;
  }
  ::testing::Test::RecordProperty("mae_compared", "bit for bit before trial " +
                                                      std::to_string(exact_until) +
                                                      ", then converged (samples were missed)");
  const std::size_t n = ref.csv.size();
  for (std::size_t j = 0; j < 2; ++j) {
    const double first = ref.csv[j].mae, last_ref = ref.csv[n - 2 + j].mae,
                 last = abused.csv[n - 2 + j].mae;
    std::printf(
        "%s: samples were missed: trials before %ld bit for bit, then axis %s converged to "
        "%.3e (reference %.3e; first trial %.3e)\n",
        what.c_str(), exact_until, ref.csv[j].axis.c_str(), last, last_ref, first);
    EXPECT_LT(last, 0.05 * first) << what << " axis " << ref.csv[j].axis << ": not converged";
  }
}

/// The first trial of `v` that missed or rejected samples (-1: none).
template <typename Statuses>
long first_missed(const Statuses& v) {
  long first = -1;
  for (const auto& s : v) {
    if (s.bad > 0 && (first < 0 || s.trial < first)) first = s.trial;
  }
  return first;
}

/// A reader in this process: the daemon's loop statistics and trial statuses as they arrive.
class Observer {
 public:
  explicit Observer(int domain) : p_(domain, test::loopback_xml()) {
    loop_ = reader(dds::TopicKind::loop_stats);
    status_ = reader(dds::TopicKind::trial_status);
  }
  struct Status {
    long trial;
    std::string axis;
    std::int64_t latency_ns;  ///< from the trial's end until the daemon wrote its status
    unsigned long bad;        ///< missing or rejected samples of the axis in the trial
  };
  void poll() {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    for (;;) {
      const dds_return_t n = dds_take(loop_, samples, infos, 64, 64);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (infos[i].valid_data)
          service_ = static_cast<const akfilc_dds_LoopStats*>(samples[i])->service;
      }
      dds_return_loan(loop_, samples, n);
    }
    for (;;) {
      const dds_return_t n = dds_take(status_, samples, infos, 64, 64);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& s = *static_cast<const akfilc_dds_TrialStatus*>(samples[i]);
        statuses_.push_back(
            {static_cast<long>(s.trial), s.axis, s.stamp_ns - s.trial_end_ns, s.rejected_samples});
      }
      dds_return_loan(status_, samples, n);
    }
  }
  std::optional<akfilc_dds_ServiceCounters> service() {
    poll();
    return service_;
  }
  const std::vector<Status>& statuses() {
    poll();
    return statuses_;
  }
  dds_entity_t participant() const { return p_.get(); }

 private:
  dds_entity_t reader(dds::TopicKind t) {
    dds_qos_t* q = dds::topic_qos(t);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);  // as akf-ilc-monitor: every sample
    const dds_entity_t r = dds_create_reader(p_.get(), dds::create_topic(p_.get(), t), q, nullptr);
    dds_delete_qos(q);
    return dds::check(r, dds::topic_name(t));
  }
  dds::Participant p_;
  dds_entity_t loop_ = 0, status_ = 0;
  std::optional<akfilc_dds_ServiceCounters> service_;
  std::vector<Status> statuses_;
};

double max_latency_ms(const std::vector<Observer::Status>& v) {
  std::int64_t m = 0;
  for (const auto& s : v) m = std::max(m, s.latency_ns);
  return static_cast<double>(m) / 1e6;
}

/// "trial:axis:samples ..." of the trials that missed samples ("none").
std::string bad_trials(const std::vector<Observer::Status>& v) {
  std::string out;
  for (const auto& s : v) {
    if (s.bad > 0)
      out += (out.empty() ? "" : " ") + std::to_string(s.trial) + ":" + s.axis + ":" +
             std::to_string(s.bad);
  }
  return out.empty() ? "none" : out;
}

/// The resident memory of a process [kB] (0 when it is gone).
long rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

}  // namespace

// (a) DDS on and nobody listening: the daemon publishes into the void and nothing of the run
// changes.
TEST(DdsAbuse, WithNoMonitorAtAllTheRunIsAsWithoutDds) {
  constexpr int kDomain = 109;
  DaemonRun ref("abuse_none_ref", -1, kTrials);
  DaemonRun dds("abuse_none_dds", kDomain, kTrials);
  await_exits({&ref, &dds});
  const auto r = ref.finish();
  const auto d = dds.finish();
  std::printf("from start to exit: %.2f s (reference %.2f s)\n", d.lifetime_s, r.lifetime_s);
  expect_complete(r, kTrials, "DDS off");
  expect_complete(d, kTrials, "DDS on, no reader");
  ASSERT_TRUE(r.loop && d.loop);
  EXPECT_NE(d.log.find("DDS: domain 109"), std::string::npos) << d.log;
  expect_loop_as_in(*r.loop, *d.loop, "no monitor at all");
  expect_same_learning(r, d, "no monitor at all");
}

// (b) Readers that stop: akf-ilc-monitor --json stopped (SIGSTOP) for most of the run, and in this
// process a reliable reader on every topic that never takes and has room for 4 samples (so that
// it soon refuses more and stops acknowledging: the kind of reader that would make a keep-all
// writer block). The daemon's trials and loop are as without DDS, it exits by itself as soon,
// and the monitor, continued, catches up: the last trial's status and Finished.
TEST(DdsAbuse, AStoppedMonitorAndAReaderThatNeverTakesHoldNothingUp) {
  constexpr int kDomain = 110;
  const std::string dir = test::fresh_dir("abuse_stuck");
  dds::Participant stuck(kDomain, test::loopback_xml());
  std::vector<dds_entity_t> stuck_readers;
  for (const auto t :
       {dds::TopicKind::state, dds::TopicKind::trial_status, dds::TopicKind::loop_stats,
        dds::TopicKind::trace, dds::TopicKind::command_reply}) {
    dds_qos_t* q = dds::topic_qos(t);
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_resource_limits(q, 4, 4, 4);
    stuck_readers.push_back(
        dds::check(dds_create_reader(stuck.get(), dds::create_topic(stuck.get(), t), q, nullptr),
                   dds::topic_name(t)));
    dds_delete_qos(q);
  }
  Process mon(test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                           {"--json", "--until-state", "Finished", "--duration", "60"}),
              dir + "/monitor.out", dir + "/monitor.err");
  ASSERT_TRUE(
      test::wait_until([&] { return mon.err().find("listening") != std::string::npos; }, 10.0))
      << mon.err();

  DaemonRun ref("abuse_stuck_ref", -1, kTrials);
  DaemonRun dds("abuse_stuck_dds", kDomain, kTrials);
  // Stopped once it has shown trial 0, continued three trials before the end.
  ASSERT_TRUE(test::wait_until(
      [&] { return mon.out().find("\"topic\":\"akfilc/trial_status\"") != std::string::npos; },
      30.0))
      << mon.out() << dds.log();
  mon.signal(SIGSTOP);
  const auto stopped_at = std::chrono::steady_clock::now();
  const std::size_t lines_when_stopped = test::json_lines(mon.out()).size();
  const long stopped_after = test::last_trial(dds.log());
  ASSERT_TRUE(dds.reported(kTrials - 3)) << dds.log();
  mon.signal(SIGCONT);
  const double stopped_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - stopped_at).count();
  std::printf("monitor stopped for %.1f s (from trial %ld to %ld)\n", stopped_s, stopped_after,
              test::last_trial(dds.log()));
  RecordProperty("monitor_stopped_s", std::to_string(stopped_s));

  await_exits({&ref, &dds});
  const auto r = ref.finish();
  const auto d = dds.finish();
  expect_complete(r, kTrials, "DDS off");
  expect_complete(d, kTrials, "stopped and stuck readers");
  ASSERT_TRUE(r.loop && d.loop);
  expect_loop_as_in(*r.loop, *d.loop, "stopped and stuck readers");
  // As soon as the reference: waiting for acknowledgements that never come costs at most 0.5 s.
  std::printf("from start to exit: %.2f s (reference %.2f s)\n", d.lifetime_s, r.lifetime_s);
  RecordProperty("lifetime_s", std::to_string(d.lifetime_s));
  RecordProperty("lifetime_s_reference", std::to_string(r.lifetime_s));
  EXPECT_LT(d.lifetime_s, r.lifetime_s + 1.0);

  // The stuck readers were there all along (matched), holding at most their 4 samples.
  for (const dds_entity_t rd : stuck_readers) {
    dds_subscription_matched_status_t sm{};
    dds_get_subscription_matched_status(rd, &sm);
    EXPECT_GE(sm.total_count, 1U) << "a stuck reader never matched the daemon";
  }
  void* held[8] = {};
  dds_sample_info_t infos[8];
  const dds_return_t n = dds_read(stuck_readers[1], held, infos, 8, 8);
  EXPECT_LE(n, 4);
  std::printf("the stuck trial-status reader holds %d sample(s)\n", static_cast<int>(n));
  if (n > 0) dds_return_loan(stuck_readers[1], held, n);

  // The monitor, continued, caught up and ended at Finished.
  const auto mst = mon.wait(15.0);
  ASSERT_TRUE(mst.exited && mst.code == 0) << test::describe(mst) << "\n" << mon.err();
  const auto lines = test::json_lines(mon.out());
  EXPECT_GT(lines.size(), lines_when_stopped);
  const auto statuses = test::of_topic(lines, "akfilc/trial_status");
  long last = -1;
  for (const auto& j : statuses) last = std::max(last, j["trial"].get<long>());
  EXPECT_EQ(last, kTrials - 1) << mon.out();
  const auto states = test::of_topic(lines, "akfilc/state");
  ASSERT_FALSE(states.empty());
  EXPECT_EQ(states.back()["state"], "Finished");
  std::printf("the continued monitor printed %zu trial statuses of %d\n", statuses.size(),
              2 * kTrials);
  // Which trials missed samples, from the statuses (when the monitor has them all; the
  // reference, without DDS, only says whether it missed any).
  struct Missed {
    long trial;
    long bad;
  };
  std::vector<Missed> missed;
  for (const auto& j : statuses)
    missed.push_back({j["trial"].get<long>(), j["rejected_samples"].get<long>()});
  expect_same_learning(
      r, d, "stopped and stuck readers",
      statuses.size() == 2U * kTrials && r.loop->missing == 0 ? first_missed(missed) : -1);
  RecordProperty("monitor_statuses", std::to_string(statuses.size()));
  // Its last loop statistics: nothing dropped or failed on the daemon's side.
  const auto loops = test::of_topic(lines, "akfilc/loop_stats");
  ASSERT_FALSE(loops.empty());
  const json& svc = loops.back()["service"];
  EXPECT_EQ(svc["samples_dropped"], 0) << svc;
  EXPECT_EQ(svc["write_errors"], 0) << svc;
  EXPECT_GT(svc["samples_written"].get<long>(), 4 * kTrials) << svc;
}

namespace {

/// What the flood sent, by kind (a successful dds_write each).
struct FloodSent {
  // Well formed, refused by the controller during a run (or rate-limited first).
  long resume = 0, start_running = 0, reset_fault = 0;
  // Malformed: rejected before anything else; each of them a stop if it were taken for one.
  long empty_id = 0, long_id = 0, unprintable_id = 0;
  long start_zero = 0, start_negative = 0, start_huge = 0;
  long other_machine = 0;  ///< ignored, not answered
  long repeated = 0;       ///< the request id of a well-formed one sent before
  long unknown_kind = 0;   ///< attempts: Cyclone's serialiser refuses them at the sender
  long failed = 0;         ///< dds_write failed otherwise (e.g. a timeout): not sent
  double seconds = 0.0;
  FloodSent& operator+=(const FloodSent& o) {
    resume += o.resume;
    start_running += o.start_running;
    reset_fault += o.reset_fault;
    empty_id += o.empty_id;
    long_id += o.long_id;
    unprintable_id += o.unprintable_id;
    start_zero += o.start_zero;
    start_negative += o.start_negative;
    start_huge += o.start_huge;
    other_machine += o.other_machine;
    repeated += o.repeated;
    unknown_kind += o.unknown_kind;
    failed += o.failed;
    seconds += o.seconds;
    return *this;
  }
  long total() const {
    return resume + start_running + reset_fault + empty_id + long_id + unprintable_id + start_zero +
           start_negative + start_huge + other_machine + repeated;
  }
  long well_formed() const { return resume + start_running + reset_fault + repeated; }
  /// Malformed with a request id of their own (the empty ones all share one, see below).
  long malformed_unique() const {
    return long_id + unprintable_id + start_zero + start_negative + start_huge;
  }
};

/// Writes commands to gantry-sim at `rate` a second until `stop`, cycling through the kinds, from
/// a writer of its own; `prefix` makes the request ids.
FloodSent flood(dds_entity_t participant, double rate, const std::atomic<bool>& stop,
                const std::string& prefix) {
  const dds_entity_t w = dds::create_writer(participant, dds::TopicKind::command);
  // Volatile: wait until the daemon's reader is matched, or nothing arrives.
  test::wait_until(
      [&] {
        dds_publication_matched_status_t pm{};
        dds_get_publication_matched_status(w, &pm);
        return pm.current_count > 0;
      },
      10.0);
  FloodSent s;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> well_formed_ids;
  for (long i = 0; !stop.load(); ++i) {
    akfilc_dds_Command c{};
    std::string machine = "gantry-sim", rid = prefix + std::to_string(i);
    c.kind = akfilc_dds_STOP;
    long* counter = nullptr;
    switch (i % 12) {
      case 0:
        c.kind = akfilc_dds_RESUME;
        counter = &s.resume;
        break;
      case 1:
        c.kind = akfilc_dds_START;
        c.trials = 3;
        counter = &s.start_running;
        break;
      case 2:
        c.kind = akfilc_dds_RESET_FAULT;
        counter = &s.reset_fault;
        break;
      case 3:
        rid.clear();
        counter = &s.empty_id;
        break;
      case 4:
        // 129 characters and more; now and then 64 kB.
        rid += std::string(i % 120 == 4 ? 65536 : 129 + i % 50, 'L');
        counter = &s.long_id;
        break;
      case 5:
        rid += "\x01\n";
        counter = &s.unprintable_id;
        break;
      case 6:
        c.kind = akfilc_dds_START;
        c.trials = 0;
        counter = &s.start_zero;
        break;
      case 7:
        c.kind = akfilc_dds_START;
        c.trials = -5;
        counter = &s.start_negative;
        break;
      case 8:
        c.kind = akfilc_dds_START;
        c.trials = 1000000000000LL;
        counter = &s.start_huge;
        break;
      case 9:
        machine = "gantry-other";
        counter = &s.other_machine;
        break;
      case 10:
        // Sent before, a dozen commands ago: a duplicate if that one was answered by the
        // controller, else (it was rate-limited, so not remembered) rate-limited again.
        c.kind = akfilc_dds_RESUME;
        rid = well_formed_ids.empty() ? rid : well_formed_ids.back();
        counter = &s.repeated;
        break;
      case 11:
        test::set_raw_kind(c, 42);
        counter = &s.unknown_kind;
        break;
    }
    c.machine_id = dds::dup(machine);
    c.request_id = dds::dup(rid);
    c.sender = dds::dup("flood\n" + std::to_string(i));
    // Under ASan not the unknown kind: Cyclone DDS 0.10.2 leaks the serdata of each write it
    // refuses (eclipse-cyclonedds/cyclonedds#1540), which LeakSanitizer would report at exit.
    const bool skip = i % 12 == 11 && test::kSanitized;
    const dds_return_t rc = skip ? DDS_RETCODE_BAD_PARAMETER : dds_write(w, &c);
    akfilc_dds_Command_free(&c, DDS_FREE_CONTENTS);
    if (i % 12 == 11) {
      EXPECT_EQ(rc, DDS_RETCODE_BAD_PARAMETER) << "an unknown kind was written";
      if (!skip) ++*counter;
    } else if (rc == DDS_RETCODE_OK) {
      ++*counter;
      if (i % 12 == 0) well_formed_ids.push_back(rid);
    } else {
      ++s.failed;
    }
    // Paced: ahead of the schedule, sleep.
    if (i % 20 == 19) {
      const auto due = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double>(static_cast<double>(i + 1) / rate));
      std::this_thread::sleep_until(due);
    }
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  dds_delete(w);
  return s;
}

}  // namespace

// (c) A flood: 4000 commands a second for 4.5 s and, from another writer after a second, for
// 1.5 s more: well-formed ones the controller refuses
// during a run, malformed ones (empty, over-long and unprintable request ids, start 0, start -5,
// start 10^12; each of them a stop if it were taken for one), another machine's, repeated request
// ids, and unknown kinds (which Cyclone refuses to serialise). The run completes as the reference
// (a daemon on another domain with the same observer and no flood), an operator's akf-ilc-ctl is
// answered by the controller in the middle of it, the log gets a few lines a second, and the
// published counters account for every command:
//   ignored = the other machine's; rejected_invalid = the malformed, less those lost (below);
//   refused + rate_limited + duplicates = the well-formed and repeated ones + the operator's;
//   accepted = 0; refused at most 20 a second from the flood's writer.
// Memory: Cyclone keeps an instance per request id on the daemon's command reader (about 1 kB)
// while the writer that sent it lives; the second flood shows that it is used again once that
// writer has gone (a writer that lives and floods for ever costs memory: see docs/operations.md).
// Lost: the command topic is reliable but keep-last 8 per instance on both sides, and an
// instance is a (machine, request id). The flood's empty request ids are one instance, so when
// more than 8 of them are in flight (written but not yet taken by the daemon's DDS thread) the
// oldest are replaced and never seen: up to all but one of them. Every other command has an
// instance of its own (a repeated id twice at most), so none of them can be lost.
TEST(DdsAbuse, ACommandFloodIsRejectedCountedAndTheRunIsUnchanged) {
  constexpr int kRefDomain = 111, kDomain = 112, kFloodTrials = 22;
  constexpr double kRate = 4000.0, kFloodS = 4.5, kSecondFloodS = 1.5;
  const std::string dir = test::fresh_dir("abuse_flood");
  Observer ref_obs(kRefDomain);
  Observer obs(kDomain);
  DaemonRun ref("abuse_flood_ref", kRefDomain, kFloodTrials);
  DaemonRun dds("abuse_flood_dds", kDomain, kFloodTrials);
  ASSERT_TRUE(dds.reported(0)) << dds.log();

  dds::Participant client(kDomain, test::loopback_xml());
  std::atomic<bool> stop{false};
  FloodSent sent;
  const long rss_before = rss_kb(dds.process().pid());
  const std::size_t log_before = test::count_of(dds.log(), "\n");
  std::thread flooder([&] { sent = flood(client.get(), kRate, stop, "flood-"); });
  // In the middle of it, the operator: resume is refused by the controller ("not paused"), not
  // rate-limited with the flood.
  std::this_thread::sleep_for(std::chrono::duration<double>(kFloodS / 2));
  const auto op = test::run_tool(
      test::concat(test::concat({test::kCtl}, test::dds_args(kDomain)),
                   {"--verbose", "--timeout", "5", "--sender", "operator", "resume"}),
      dir, "ctl_resume");
  // The floods end five trials before the end at the latest: a start that reached the daemon at
  // Finished would be accepted and change the run.
  const auto run_ends = [&] { return test::last_trial(dds.log()) >= kFloodTrials - 5; };
  test::wait_until(run_ends, kFloodS / 2 - op.seconds, 0.01);
  stop = true;
  flooder.join();
  const long rss_flood = rss_kb(dds.process().pid());
  // The flood's writer is gone: what Cyclone kept of its instances goes with it. A second flood,
  // from a new writer, shows whether the memory is used again.
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const long rss_gone = rss_kb(dds.process().pid());
  stop = false;
  FloodSent second;
  std::thread flooder2([&] { second = flood(client.get(), kRate, stop, "again-"); });
  test::wait_until(run_ends, kSecondFloodS, 0.01);
  stop = true;
  flooder2.join();
  const long rss_second = rss_kb(dds.process().pid());
  const FloodSent first = sent;
  sent += second;
  const long trial_at_end = test::last_trial(dds.log());
  EXPECT_LT(trial_at_end, kFloodTrials - 2) << "the flood ran too long to be sure of the run";
  EXPECT_TRUE(test::exited_with(op, 1)) << test::describe(op);
  EXPECT_NE(op.err.find("rejected resume: not paused"), std::string::npos) << op.err;
  std::smatch m;
  const std::regex written(R"(written ([0-9]+) time)");
  const long op_writes =
      std::regex_search(op.err, m, written) ? std::stol(m[1].str()) : 1;  // 2 if re-sent

  std::printf(
      "flood: %ld + %ld commands in %.1f + %.1f s (%.0f a second; %ld unknown kinds refused by "
      "the sender's serialiser, %ld writes failed), until trial %ld of %d; operator's resume "
      "answered in %.2f s\n",
      first.total(), second.total(), first.seconds, second.seconds,
      static_cast<double>(sent.total()) / sent.seconds, sent.unknown_kind, sent.failed,
      trial_at_end, kFloodTrials, op.seconds);
  RecordProperty("flood_commands", std::to_string(sent.total()));
  RecordProperty("flood_rate", std::to_string(static_cast<double>(sent.total()) / sent.seconds));
  EXPECT_GT(static_cast<double>(sent.total()) / sent.seconds, 1000.0)
      << "not much of a flood: the test machine is too slow for it";

  // The counters account for every command, once the DDS thread has caught up.
  const auto accounted = [&](const akfilc_dds_ServiceCounters& c) {
    return c.ignored == static_cast<std::uint64_t>(sent.other_machine) &&
           c.rejected_refused + c.rate_limited + c.duplicates + c.accepted ==
               static_cast<std::uint64_t>(sent.well_formed() + op_writes) &&
           c.rejected_invalid >= static_cast<std::uint64_t>(sent.malformed_unique() + 1);
  };
  test::wait_until(
      [&] {
        const auto c = obs.service();
        return c && accounted(*c);
      },
      15.0, 0.05);
  const auto d = dds.finish();
  const auto r = ref.finish();
  const auto c = obs.service();  // the last: written as the daemon stopped
  ASSERT_TRUE(c.has_value());
  std::printf(
      "counters: commands %llu = accepted %llu + invalid %llu + refused %llu + rate-limited %llu "
      "+ duplicates %llu; ignored %llu; samples written %llu, dropped %llu, write errors %llu\n",
      static_cast<unsigned long long>(c->commands), static_cast<unsigned long long>(c->accepted),
      static_cast<unsigned long long>(c->rejected_invalid),
      static_cast<unsigned long long>(c->rejected_refused),
      static_cast<unsigned long long>(c->rate_limited),
      static_cast<unsigned long long>(c->duplicates), static_cast<unsigned long long>(c->ignored),
      static_cast<unsigned long long>(c->samples_written),
      static_cast<unsigned long long>(c->samples_dropped),
      static_cast<unsigned long long>(c->write_errors));
  const long lost_empty =
      sent.empty_id + sent.malformed_unique() - static_cast<long>(c->rejected_invalid);
  std::printf(
      "sent: well formed %ld (+ the operator's %ld), malformed %ld (of them %ld with the "
      "empty request id, %ld of which replaced in the keep-last history), other "
      "machine's %ld\n",
      sent.well_formed(), op_writes, sent.malformed_unique() + sent.empty_id, sent.empty_id,
      lost_empty, sent.other_machine);
  RecordProperty("rejected_invalid", std::to_string(c->rejected_invalid));
  RecordProperty("rejected_refused", std::to_string(c->rejected_refused));
  RecordProperty("rate_limited", std::to_string(c->rate_limited));
  RecordProperty("duplicates", std::to_string(c->duplicates));
  RecordProperty("ignored", std::to_string(c->ignored));
  RecordProperty("lost_empty_id", std::to_string(lost_empty));
  EXPECT_TRUE(accounted(*c));
  EXPECT_EQ(c->commands, c->accepted + c->rejected_invalid + c->rejected_refused + c->rate_limited +
                             c->duplicates);
  EXPECT_EQ(c->accepted, 0U);
  EXPECT_EQ(c->ignored, static_cast<std::uint64_t>(sent.other_machine));
  EXPECT_GE(lost_empty, 0);
  EXPECT_LT(lost_empty, sent.empty_id);
  // The flood's writer gets 20 a second to the controller (a burst of 20 to start with), the
  // operator's one writer its own.
  EXPECT_LE(c->rejected_refused, static_cast<std::uint64_t>(20.0 * sent.seconds + 2 * 20 + 1 + 2));
  EXPECT_GT(c->rejected_refused, 0U);
  EXPECT_GT(c->rate_limited, static_cast<std::uint64_t>(sent.well_formed() / 2));
  EXPECT_LE(c->duplicates, static_cast<std::uint64_t>(sent.repeated + op_writes - 1));
  EXPECT_EQ(c->samples_dropped, 0U);
  EXPECT_EQ(c->write_errors, 0U);

  // The run: complete, as the reference's, its statuses on time, the daemon's memory and log
  // not blown up.
  expect_complete(r, kFloodTrials, "reference");
  expect_complete(d, kFloodTrials, "flooded");
  ASSERT_TRUE(r.loop && d.loop);
  expect_loop_as_in(*r.loop, *d.loop, "command flood");
  const long missed = first_missed(obs.statuses()), missed_ref = first_missed(ref_obs.statuses());
  expect_same_learning(r, d, "command flood",
                       missed < 0       ? missed_ref
                       : missed_ref < 0 ? missed
                                        : std::min(missed, missed_ref));
  EXPECT_EQ(test::count_of(d.log, "command resume from 'operator'"), 1U) << d.log;
  EXPECT_EQ(d.log.find("): accepted"), std::string::npos) << d.log;
  const std::size_t log_lines = test::count_of(d.log, "\n") - log_before;
  std::printf(
      "daemon log: %zu lines during and after the floods; resident memory %ld kB before, "
      "%ld after the first flood, %ld when its writer had gone, %ld after the second; "
      "status written after the trial's end: max %.1f ms (reference %.1f ms)\n"
      "trials that missed samples (trial:axis:samples): flooded %s; reference %s\n",
      log_lines, rss_before, rss_flood, rss_gone, rss_second, max_latency_ms(obs.statuses()),
      max_latency_ms(ref_obs.statuses()), bad_trials(obs.statuses()).c_str(),
      bad_trials(ref_obs.statuses()).c_str());
  RecordProperty("log_lines", std::to_string(log_lines));
  RecordProperty("rss_growth_kb", std::to_string(rss_flood - rss_before));
  RecordProperty("rss_growth_second_kb", std::to_string(rss_second - rss_gone));
  RecordProperty("status_latency_max_ms", std::to_string(max_latency_ms(obs.statuses())));
  // Trials' lines and a few rejections a second with a summary each.
  EXPECT_LE(log_lines, static_cast<std::size_t>(kFloodTrials + 10 * (sent.seconds + 2) + 20))
      << d.log;
  // Resident memory is ASan's under a sanitizer (quarantine, shadow): bounded in the plain build.
  if (!test::kSanitized) {
    EXPECT_LT(rss_flood - rss_before, 64 * 1024) << "kB";
    const double kept_per_command =
        static_cast<double>(rss_flood - rss_before) / static_cast<double>(first.total());
    EXPECT_LT(static_cast<double>(rss_second - rss_gone),
              0.5 * kept_per_command * static_cast<double>(second.total()) + 2048.0)
        << "kB: the first flood's memory was not used again";
  }
  EXPECT_EQ(obs.statuses().size(), 2U * kFloodTrials);
  EXPECT_LT(max_latency_ms(obs.statuses()), 2000.0);
}

// An akf-ilc-monitor of today against an older daemon, whose LoopStats lack the service counters:
// it shows the sample with the counters at 0. (With ServiceCounters @appendable, Cyclone 0.10.2
// aborted the monitor in dds_take.)
TEST(DdsCompat, TheMonitorReadsAnOlderDaemonsLoopStats) {
  constexpr int kDomain = 116;
  const std::string dir = test::fresh_dir("compat_old_loop_stats");
  Process old({AKFILC_OLD_WRITER_PATH, std::to_string(kDomain), "10"}, dir + "/old.out",
              dir + "/old.err");
  ASSERT_TRUE(
      test::wait_until([&] { return old.err().find("written") != std::string::npos; }, 10.0))
      << old.err();
  const auto mon =
      test::run_tool(test::concat(test::concat({test::kMonitor}, test::dds_args(kDomain)),
                                  {"--json", "--duration", "1.5"}),
                     dir, "monitor");
  ASSERT_TRUE(test::exited_with(mon, 0)) << test::describe(mon);
  const auto loops = test::of_topic(test::json_lines(mon.out), "akfilc/loop_stats");
  ASSERT_EQ(loops.size(), 1U) << mon.out;
  EXPECT_EQ(loops[0]["machine_id"], "gantry-old");
  EXPECT_EQ(loops[0]["since_start"]["cycles"], 1234);
  EXPECT_EQ(loops[0]["service"]["commands"], 0);
  EXPECT_EQ(loops[0]["service"]["samples_written"], 0);
}

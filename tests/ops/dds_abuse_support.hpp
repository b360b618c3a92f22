#pragma once
// What the DDS abuse tests share: two daemons side by side (DaemonRun), a DDS observer of their
// status, and the checks that the abused run is the reference run.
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

namespace akfilc::dds_abuse_test {

using namespace akfilc;
using nlohmann::json;
using test::Process;

constexpr int kTrials = 12;

/// config/default.yaml at its 100 Hz with N = 50 (see test::ops_config), `trials`, exiting when
/// done; DDS on `domain` (traces on, as shipped), or off when domain < 0.
inline std::string loop_config(const std::string& dir, int domain, int trials) {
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

inline std::optional<LoopLine> loop_line(const std::string& out) {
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
inline long persisted_next_trial(const std::string& state_dir) {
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
inline void await_exits(const std::vector<DaemonRun*>& runs, double timeout_s = 40.0) {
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
inline void expect_complete(const DaemonRun::Result& r, int trials, const std::string& what) {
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
inline void expect_loop_as_in(const LoopLine& ref, const LoopLine& abused,
                              const std::string& what) {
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
inline void expect_same_learning(const DaemonRun::Result& ref, const DaemonRun::Result& abused,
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

inline double max_latency_ms(const std::vector<Observer::Status>& v) {
  std::int64_t m = 0;
  for (const auto& s : v) m = std::max(m, s.latency_ns);
  return static_cast<double>(m) / 1e6;
}

/// "trial:axis:samples ..." of the trials that missed samples ("none").
inline std::string bad_trials(const std::vector<Observer::Status>& v) {
  std::string out;
  for (const auto& s : v) {
    if (s.bad > 0)
      out += (out.empty() ? "" : " ") + std::to_string(s.trial) + ":" + s.axis + ":" +
             std::to_string(s.bad);
  }
  return out.empty() ? "none" : out;
}

/// The resident memory of a process [kB] (0 when it is gone).
inline long rss_kb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return 0;
}

}  // namespace akfilc::dds_abuse_test

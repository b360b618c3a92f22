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
#include "dds_abuse_support.hpp"
#include "ops_harness.hpp"
#include <akfilc/dds/domain.hpp>
#include <akfilc/persistence/state_file.hpp>

using namespace akfilc;
using nlohmann::json;
using test::Process;
using namespace akfilc::dds_abuse_test;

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

namespace {

// The first trial whose status says it missed samples (-1: none).
long first_missed_in(const std::vector<json>& statuses) {
  struct Missed {
    long trial;
    long bad;
  };
  std::vector<Missed> missed;
  for (const auto& j : statuses)
    missed.push_back({j["trial"].get<long>(), j["rejected_samples"].get<long>()});
  return first_missed(missed);
}

// A reliable reader on every topic that never takes and has room for 4 samples.
std::vector<dds_entity_t> stuck_readers_on(const dds::Participant& stuck) {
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
  return stuck_readers;
}

// The stuck readers were there all along (matched), holding at most their 4 samples.
void expect_stuck_readers_held_at_most_four(const std::vector<dds_entity_t>& stuck_readers) {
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
}

}  // namespace

// (b) Readers that stop: akf-ilc-monitor --json stopped (SIGSTOP) for most of the run, and in this
// process a reliable reader on every topic that never takes and has room for 4 samples (so that
// it soon refuses more and stops acknowledging: the kind of reader that would make a keep-all
// writer block). The daemon's trials and loop are as without DDS, it exits by itself as soon,
// and the monitor, continued, catches up: the last trial's status and Finished.
TEST(DdsAbuse, AStoppedMonitorAndAReaderThatNeverTakesHoldNothingUp) {
  constexpr int kDomain = 110;
  const std::string dir = test::fresh_dir("abuse_stuck");
  dds::Participant stuck(kDomain, test::loopback_xml());
  const std::vector<dds_entity_t> stuck_readers = stuck_readers_on(stuck);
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

  expect_stuck_readers_held_at_most_four(stuck_readers);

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
  expect_same_learning(
      r, d, "stopped and stuck readers",
      statuses.size() == 2U * kTrials && r.loop->missing == 0 ? first_missed_in(statuses) : -1);
  RecordProperty("monitor_statuses", std::to_string(statuses.size()));
  // Its last loop statistics: nothing dropped or failed on the daemon's side.
  const auto loops = test::of_topic(lines, "akfilc/loop_stats");
  ASSERT_FALSE(loops.empty());
  const json& svc = loops.back()["service"];
  EXPECT_EQ(svc["samples_dropped"], 0) << svc;
  EXPECT_EQ(svc["write_errors"], 0) << svc;
  EXPECT_GT(svc["samples_written"].get<long>(), 4 * kTrials) << svc;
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

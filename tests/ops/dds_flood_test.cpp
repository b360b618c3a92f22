// A command flood against the real akf-ilcd (label dds), beside a reference daemon: see
// dds_abuse_test.cpp for the method.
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

/// Command number i of the flood (its kind by i % 12) in `c`, with its machine and request id;
/// returns the counter of its kind.
long* flood_command(long i, const std::vector<std::string>& well_formed_ids, FloodSent& s,
                    akfilc_dds_Command& c, std::string& machine, std::string& rid) {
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
  return counter;
}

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
    long* counter = flood_command(i, well_formed_ids, s, c, machine, rid);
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

// The counters account for every command sent, once the DDS thread has caught up.
bool accounted(const akfilc_dds_ServiceCounters& c, const FloodSent& sent, long op_writes) {
  return c.ignored == static_cast<std::uint64_t>(sent.other_machine) &&
         c.rejected_refused + c.rate_limited + c.duplicates + c.accepted ==
             static_cast<std::uint64_t>(sent.well_formed() + op_writes) &&
         c.rejected_invalid >= static_cast<std::uint64_t>(sent.malformed_unique() + 1);
}

// Every command counted once where it belongs: none accepted, the other machine's ignored,
// the refusals within the rate limit, the empty request ids lost only to their keep-last history.
void expect_counters_of_the_flood(const akfilc_dds_ServiceCounters& cc, const FloodSent& sent,
                                  long op_writes) {
  const akfilc_dds_ServiceCounters* c = &cc;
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
  ::testing::Test::RecordProperty("rejected_invalid", std::to_string(c->rejected_invalid));
  ::testing::Test::RecordProperty("rejected_refused", std::to_string(c->rejected_refused));
  ::testing::Test::RecordProperty("rate_limited", std::to_string(c->rate_limited));
  ::testing::Test::RecordProperty("duplicates", std::to_string(c->duplicates));
  ::testing::Test::RecordProperty("ignored", std::to_string(c->ignored));
  ::testing::Test::RecordProperty("lost_empty_id", std::to_string(lost_empty));
  EXPECT_TRUE(accounted(*c, sent, op_writes));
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
}

// How often akf-ilc-ctl wrote its command (--verbose says so; 2 if it re-sent it).
long operator_writes(const std::string& err) {
  std::smatch m;
  const std::regex written(R"(written ([0-9]+) time)");
  return std::regex_search(err, m, written) ? std::stol(m[1].str()) : 1;
}

// What was sent, and that it was a flood at all on this machine.
void expect_a_real_flood(const FloodSent& first, const FloodSent& second, const FloodSent& sent,
                         long trial_at_end, int trials, double op_seconds) {
  std::printf(
      "flood: %ld + %ld commands in %.1f + %.1f s (%.0f a second; %ld unknown kinds refused by "
      "the sender's serialiser, %ld writes failed), until trial %ld of %d; operator's resume "
      "answered in %.2f s\n",
      first.total(), second.total(), first.seconds, second.seconds,
      static_cast<double>(sent.total()) / sent.seconds, sent.unknown_kind, sent.failed,
      trial_at_end, trials, op_seconds);
  ::testing::Test::RecordProperty("flood_commands", std::to_string(sent.total()));
  ::testing::Test::RecordProperty("flood_rate",
                                  std::to_string(static_cast<double>(sent.total()) / sent.seconds));
  EXPECT_GT(static_cast<double>(sent.total()) / sent.seconds, 1000.0)
      << "not much of a flood: the test machine is too slow for it";
}

struct Resident {
  long before = 0, flood = 0, gone = 0, second = 0;  ///< kB
};

// The daemon during the floods: every status published and on time, a few log lines a second,
// memory bounded, and the first flood's memory used again by the second.
void expect_the_daemon_held_up(const std::string& log, std::size_t log_before, const Resident& rss,
                               const FloodSent& first, const FloodSent& second,
                               const FloodSent& sent, const std::vector<Observer::Status>& flooded,
                               const std::vector<Observer::Status>& reference, int trials) {
  const std::size_t log_lines = test::count_of(log, "\n") - log_before;
  std::printf(
      "daemon log: %zu lines during and after the floods; resident memory %ld kB before, "
      "%ld after the first flood, %ld when its writer had gone, %ld after the second; "
      "status written after the trial's end: max %.1f ms (reference %.1f ms)\n"
      "trials that missed samples (trial:axis:samples): flooded %s; reference %s\n",
      log_lines, rss.before, rss.flood, rss.gone, rss.second, max_latency_ms(flooded),
      max_latency_ms(reference), bad_trials(flooded).c_str(), bad_trials(reference).c_str());
  ::testing::Test::RecordProperty("log_lines", std::to_string(log_lines));
  ::testing::Test::RecordProperty("rss_growth_kb", std::to_string(rss.flood - rss.before));
  ::testing::Test::RecordProperty("rss_growth_second_kb", std::to_string(rss.second - rss.gone));
  ::testing::Test::RecordProperty("status_latency_max_ms", std::to_string(max_latency_ms(flooded)));
  // Trials' lines and a few rejections a second with a summary each.
  EXPECT_LE(log_lines, static_cast<std::size_t>(trials + 10 * (sent.seconds + 2) + 20)) << log;
  // Resident memory is ASan's under a sanitizer (quarantine, shadow): bounded in the plain build.
  if (!test::kSanitized) {
    EXPECT_LT(rss.flood - rss.before, 64 * 1024) << "kB";
    const double kept_per_command =
        static_cast<double>(rss.flood - rss.before) / static_cast<double>(first.total());
    EXPECT_LT(static_cast<double>(rss.second - rss.gone),
              0.5 * kept_per_command * static_cast<double>(second.total()) + 2048.0)
        << "kB: the first flood's memory was not used again";
  }
  EXPECT_EQ(flooded.size(), 2U * static_cast<std::size_t>(trials));
  EXPECT_LT(max_latency_ms(flooded), 2000.0);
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
  const long op_writes = operator_writes(op.err);
  expect_a_real_flood(first, second, sent, trial_at_end, kFloodTrials, op.seconds);

  test::wait_until(
      [&] {
        const auto c = obs.service();
        return c && accounted(*c, sent, op_writes);
      },
      15.0, 0.05);
  const auto d = dds.finish();
  const auto r = ref.finish();
  const auto c = obs.service();  // the last: written as the daemon stopped
  ASSERT_TRUE(c.has_value());
  expect_counters_of_the_flood(*c, sent, op_writes);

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
  expect_the_daemon_held_up(d.log, log_before, {rss_before, rss_flood, rss_gone, rss_second}, first,
                            second, sent, obs.statuses(), ref_obs.statuses(), kFloodTrials);
}

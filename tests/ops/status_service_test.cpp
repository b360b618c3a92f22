// The daemon's DDS thread in-process (label dds): ops::StatusService with a stand-in for the
// controller, commands written by the test as any peer could write them. Every command is
// counted once and by its reason, and the counters are the ones published on akfilc/loop_stats;
// one flooding writer does not lock another out; a flood does not flood the log, and a peer's
// text cannot forge log lines. Domains 113..115 (tests/ops's), loopback only.
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include "../support/sanitizer.hpp"
#include "ops_harness.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/dds/domain.hpp>
#include <akfilc/ops/status_service.hpp>

using namespace akfilc;

namespace {

/// The controller's side: accepts pause, refuses everything else, and remembers what it got.
struct FakeController {
  std::mutex mutex;
  std::vector<ops::Command> got;
  daemon::CommandResult operator()(const ops::Command& c) {
    std::lock_guard<std::mutex> lock(mutex);
    got.push_back(c);
    if (c.kind == ops::CommandKind::pause) return {true, "pausing"};
    return {false, "not now"};
  }
  std::size_t count() {
    std::lock_guard<std::mutex> lock(mutex);
    return got.size();
  }
};

/// A StatusService on `domain` with statistics every 0.1 s.
struct Service {
  explicit Service(int domain, const std::string& name)
      : dir(test::fresh_dir(name)),
        cfg(daemon::load_daemon_config(
            test::ops_config(dir, domain, 0, {{"stats_period: 1.0 ", "stats_period: 0.1 "}}))),
        service(std::make_unique<ops::StatusService>(
            cfg, stats, [this](const ops::Command& c) { return controller(c); }, "test")) {}
  std::string dir;
  daemon::DaemonConfig cfg;
  runtime::LoopStats stats;
  FakeController controller;
  std::unique_ptr<ops::StatusService> service;
};

/// A peer on the domain: a command writer (as any client's), a reply reader and a loop-statistics
/// reader.
class Peer {
 public:
  explicit Peer(int domain) : p_(domain, test::loopback_xml()) {
    writer_ = dds::create_writer(p_.get(), dds::TopicKind::command);
    replies_ = dds::create_reader(p_.get(), dds::TopicKind::command_reply);
    dds_qos_t* q = dds::topic_qos(dds::TopicKind::loop_stats);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
    loop_ = dds_create_reader(p_.get(), dds::create_topic(p_.get(), dds::TopicKind::loop_stats), q,
                              nullptr);
    dds_delete_qos(q);
  }
  /// Until the daemon's command reader and reply writer are matched.
  bool matched(double timeout_s = 10.0) {
    return test::wait_until(
        [&] {
          dds_publication_matched_status_t pm{};
          dds_subscription_matched_status_t sm{};
          dds_get_publication_matched_status(writer_, &pm);
          dds_get_subscription_matched_status(replies_, &sm);
          return pm.current_count > 0 && sm.current_count > 0;
        },
        timeout_s);
  }
  /// `kind` as the wire's int32: a value beyond the IDL enum's is no akfilc_dds_CommandKind.
  dds_return_t send(const std::string& machine, const std::string& id, std::int32_t kind,
                    std::int64_t trials = 0, const std::string& sender = "status-service-test") {
    akfilc_dds_Command c{};
    c.machine_id = dds::dup(machine);
    c.request_id = dds::dup(id);
    c.sender = dds::dup(sender);
    test::set_raw_kind(c, kind);
    c.trials = trials;
    const dds_return_t rc = dds_write(writer_, &c);
    akfilc_dds_Command_free(&c, DDS_FREE_CONTENTS);
    return rc;
  }
  /// The replies received so far, by request id (the last of each).
  std::map<std::string, std::pair<bool, std::string>>& replies() {
    void* samples[32] = {};
    dds_sample_info_t infos[32];
    for (;;) {
      const dds_return_t n = dds_take(replies_, samples, infos, 32, 32);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& r = *static_cast<const akfilc_dds_CommandReply*>(samples[i]);
        got_[r.request_id] = {r.accepted, r.reason};
        ++reply_count_;
      }
      dds_return_loan(replies_, samples, n);
    }
    return got_;
  }
  std::size_t reply_count() {
    replies();
    return reply_count_;
  }
  /// The service counters of the latest loop-statistics sample.
  std::optional<akfilc_dds_ServiceCounters> counters() {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    for (;;) {
      const dds_return_t n = dds_take(loop_, samples, infos, 64, 64);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (infos[i].valid_data)
          last_ = static_cast<const akfilc_dds_LoopStats*>(samples[i])->service;
      }
      dds_return_loan(loop_, samples, n);
    }
    return last_;
  }
  /// Waits until the published counters account for `n` commands (answered or ignored).
  std::optional<akfilc_dds_ServiceCounters> counted(std::uint64_t n, double timeout_s = 10.0) {
    test::wait_until(
        [&] {
          const auto c = counters();
          return c && c->commands + c->ignored >= n;
        },
        timeout_s, 0.02);
    return counters();
  }
  /// Waits until the published counters have not changed for `quiet_s`.
  std::optional<akfilc_dds_ServiceCounters> settled(double quiet_s = 0.6, double timeout_s = 10) {
    auto before = counters();
    auto since = std::chrono::steady_clock::now();
    test::wait_until(
        [&] {
          const auto now = counters();
          const auto t = std::chrono::steady_clock::now();
          if (!now || !before ||
              now->commands + now->ignored != before->commands + before->ignored) {
            before = now;
            since = t;
            return false;
          }
          return std::chrono::duration<double>(t - since).count() >= quiet_s;
        },
        timeout_s, 0.02);
    return counters();
  }

 private:
  dds::Participant p_;
  dds_entity_t writer_ = 0, replies_ = 0, loop_ = 0;
  std::map<std::string, std::pair<bool, std::string>> got_;
  std::size_t reply_count_ = 0;
  std::optional<akfilc_dds_ServiceCounters> last_;
};

std::string id(const std::string& what, int i) {
  return "sst-" + what + "-" + std::to_string(i);
}

}  // namespace

TEST(StatusService, EveryCommandIsCountedOnceByItsReasonAndPublished) {
  Service s(113, "sst_counted");
  Peer peer(113);
  ASSERT_TRUE(peer.matched());
  std::uint64_t sent = 0;
  const auto send = [&](const std::string& machine, const std::string& rid,
                        akfilc_dds_CommandKind k, std::int64_t trials = 0) {
    ASSERT_EQ(peer.send(machine, rid, k, trials), DDS_RETCODE_OK) << rid;
    ++sent;
  };
  // Well formed: 3 accepted (pause), 2 refused by the controller (resume, start 5).
  for (int i = 0; i < 3; ++i) send("gantry-sim", id("pause", i), akfilc_dds_PAUSE);
  send("gantry-sim", id("resume", 0), akfilc_dds_RESUME);
  send("gantry-sim", id("start", 0), akfilc_dds_START, 5);
  // Malformed (8), each of them a stop if it were taken for one.
  send("gantry-sim", "", akfilc_dds_STOP);
  send("gantry-sim", std::string(129, 'x'), akfilc_dds_STOP);
  send("gantry-sim", std::string(70000, 'y'), akfilc_dds_STOP);
  send("gantry-sim", "bad\x01id", akfilc_dds_STOP);
  send("gantry-sim", "with\nnewline", akfilc_dds_STOP);
  send("gantry-sim", id("start0", 0), akfilc_dds_START, 0);
  send("gantry-sim", id("start-", 0), akfilc_dds_START, -3);
  send("gantry-sim", id("start-huge", 0), akfilc_dds_START, 1000000000000LL);
  // Another machine's (2): not answered, not acted on.
  send("gantry-other", id("other", 0), akfilc_dds_STOP);
  send("", id("other", 1), akfilc_dds_STOP);
  // Repeats of answered request ids (2): the same reply, acted on once.
  send("gantry-sim", id("pause", 0), akfilc_dds_PAUSE);
  send("gantry-sim", id("resume", 0), akfilc_dds_RESUME);
  // An enum beyond the IDL's never leaves the sender: Cyclone's serialiser refuses it. (Not under
  // ASan: Cyclone DDS 0.10.2 leaks the refused write's serdata, cyclonedds#1540.)
  if (!test::kSanitized) {
    EXPECT_EQ(peer.send("gantry-sim", id("kind", 0), 42), DDS_RETCODE_BAD_PARAMETER);
  }

  const auto c = peer.counted(sent);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->commands, sent - 2);
  EXPECT_EQ(c->accepted, 3U);
  EXPECT_EQ(c->rejected_refused, 2U);
  EXPECT_EQ(c->rejected_invalid, 8U);
  EXPECT_EQ(c->rate_limited, 0U);
  EXPECT_EQ(c->duplicates, 2U);
  EXPECT_EQ(c->ignored, 2U);
  EXPECT_EQ(c->commands, c->accepted + c->rejected_invalid + c->rejected_refused + c->rate_limited +
                             c->duplicates);
  EXPECT_EQ(c->samples_dropped, 0U);
  EXPECT_EQ(c->write_errors, 0U);
  // The controller saw the five well-formed ones, once each, nothing malformed.
  EXPECT_EQ(s.controller.count(), 5U);
  // counters() (the daemon's summary at exit) says the same.
  const ops::ServiceCounters mine = s.service->counters();
  EXPECT_EQ(mine.commands, c->commands);
  EXPECT_EQ(mine.rejected_invalid, c->rejected_invalid);
  EXPECT_EQ(mine.ignored, c->ignored);
  EXPECT_EQ(mine.rejected(), 10U);
  EXPECT_GE(mine.written, c->samples_written);

  // Replies: the malformed with a usable id say why under it; the others under "".
  ASSERT_TRUE(test::wait_until([&] { return peer.reply_count() >= sent - 2; }, 5.0))
      << peer.reply_count();
  auto& r = peer.replies();
  EXPECT_EQ(r[id("start0", 0)], std::make_pair(false, std::string("start needs a number of "
                                                                  "trials in 1..100000000")));
  EXPECT_EQ(r[id("pause", 0)], std::make_pair(true, std::string("pausing")));
  EXPECT_EQ(r[""].second, "request_id must be 1..128 printable characters");
  EXPECT_EQ(r.count(id("other", 0)), 0U);
}

// One writer's flood is rate-limited; another writer (an operator's akf-ilc-ctl) is not. (Before
// the buckets were per writer, the flood used up everybody's 20 a second and the operator's
// command was refused as "too many commands".)
TEST(StatusService, AFloodingWriterDoesNotLockAnotherWriterOut) {
  Service s(114, "sst_writers");
  Peer flood(114);
  Peer op(114);
  ASSERT_TRUE(flood.matched());
  ASSERT_TRUE(op.matched());
  constexpr int kFlood = 300;
  for (int i = 0; i < kFlood; ++i)
    ASSERT_EQ(flood.send("gantry-sim", id("flood", i), akfilc_dds_RESUME), DDS_RETCODE_OK);
  ASSERT_EQ(op.send("gantry-sim", "operator-pause", akfilc_dds_PAUSE), DDS_RETCODE_OK);
  const auto c = op.counted(kFlood + 1);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->commands, kFlood + 1U);
  EXPECT_EQ(c->accepted, 1U);
  EXPECT_GE(c->rate_limited, kFlood / 2U) << "burst 20, then 20 a second";
  EXPECT_EQ(c->rejected_refused + c->rate_limited, static_cast<std::uint64_t>(kFlood));
  ASSERT_TRUE(test::wait_until([&] { return op.replies().count("operator-pause") > 0; }, 5.0));
  EXPECT_EQ(op.replies()["operator-pause"], std::make_pair(true, std::string("pausing")));
  ASSERT_TRUE(test::wait_until([&] { return flood.reply_count() >= kFlood; }, 5.0));
  std::size_t limited = 0;
  for (const auto& [rid, r] : flood.replies())
    limited += r.second == "too many commands: at most 20 per second from one sender" ? 1 : 0;
  EXPECT_EQ(limited, c->rate_limited);
}

// A flood of malformed commands leaves a few log lines and a count of the rest, and what a peer
// sends (its sender name, its request id) reaches the log without line breaks and cut short.
TEST(StatusService, AFloodDoesNotFloodTheLogAndPeersCannotForgeLogLines) {
  std::ostringstream captured;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(captured);
  auto old = spdlog::default_logger();
  spdlog::set_default_logger(std::make_shared<spdlog::logger>("capture", sink));
  {
    Service s(115, "sst_log");
    Peer peer(115);
    ASSERT_TRUE(peer.matched());
    const std::string forged = "x\n12:00:00.000 info: state Finished (trial 50)";
    constexpr int kBad = 500;
    for (int i = 0; i < kBad; ++i)
      ASSERT_EQ(peer.send("gantry-sim", "", akfilc_dds_STOP, 0, forged + std::string(500, 'z')),
                DDS_RETCODE_OK);
    ASSERT_EQ(peer.send("gantry-sim", "accepted-one", akfilc_dds_PAUSE, 0, forged), DDS_RETCODE_OK);
    const auto c = peer.settled();
    ASSERT_TRUE(c.has_value());
    // Keep-last 8 per request id: the 500 share one id (""), so some may have been replaced
    // before the service took them; each one taken is counted.
    EXPECT_GE(c->rejected_invalid, 1U);
    EXPECT_LE(c->rejected_invalid, static_cast<std::uint64_t>(kBad));
    EXPECT_EQ(c->accepted, 1U);
    std::this_thread::sleep_for(std::chrono::milliseconds(1300));  // the throttle's summary
    peer.counters();
  }
  spdlog::set_default_logger(old);
  const std::string log = captured.str();
  const std::size_t lines = test::count_of(log, "\n");
  EXPECT_LE(lines, 20U) << log;
  EXPECT_NE(log.find("rejected as malformed"), std::string::npos) << log;
  EXPECT_NE(log.find("more rejected commands"), std::string::npos) << log;
  EXPECT_NE(log.find("command pause from 'x?12:00:00.000 info: state Finished (trial 50)'"),
            std::string::npos)
      << log;
  for (std::istringstream in(log); !in.eof();) {
    std::string line;
    std::getline(in, line);
    EXPECT_LT(line.size(), 400U) << line;
    EXPECT_NE(line.rfind("12:00:00.000", 0), 0U) << "a sender's newline reached the log:\n" << log;
  }
}

// ops::CommandGate without DDS (label unit): what the DDS abuse tests check end to end, here with
// a stepped clock. Another machine's commands are ignored; malformed ones are rejected before the
// controller sees them; a request id answered before gets the same answer and is acted on once;
// each writer has its own 20-a-second bucket; the log keeps a few rejections a second per writer
// and says how many it left out.
#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <akfilc/ops/command_gate.hpp>

using namespace akfilc;
using ops::CommandGate;
using ops::Outcome;

namespace {

using Clock = CommandGate::Clock;
using std::chrono::milliseconds;

/// Accepts pause, refuses everything else, and remembers what it got.
struct Controller {
  std::vector<ops::Command> got;
  daemon::CommandResult operator()(const ops::Command& c) {
    got.push_back(c);
    if (c.kind == ops::CommandKind::pause) return {true, "pausing"};
    return {false, "not now"};
  }
};

struct Gate {
  Controller controller;
  CommandGate gate{"gantry-sim", [this](const ops::Command& c) { return controller(c); }};
  Clock::time_point t0 = Clock::now();

  std::optional<ops::GateReply> send(const std::string& id, ops::CommandKind kind,
                                     std::uint64_t writer = 1, Clock::duration at = {},
                                     std::int64_t trials = 0, const char* sender = "test") {
    ops::IncomingCommand c;
    c.machine_id = "gantry-sim";
    c.request_id = id.c_str();
    c.sender = sender;
    c.kind = kind;
    c.trials = trials;
    c.writer = writer;
    return gate.decide(c, t0 + at);
  }
};

/// The default logger into a string while it lives.
class CapturedLog {
 public:
  CapturedLog() : old_(spdlog::default_logger()) {
    spdlog::set_default_logger(std::make_shared<spdlog::logger>(
        "capture", std::make_shared<spdlog::sinks::ostream_sink_st>(text_)));
  }
  ~CapturedLog() { spdlog::set_default_logger(old_); }
  std::string text() const { return text_.str(); }
  std::size_t count(const std::string& what) const {
    std::size_t n = 0;
    const std::string s = text_.str();
    for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
    return n;
  }

 private:
  std::ostringstream text_;
  std::shared_ptr<spdlog::logger> old_;
};

}  // namespace

TEST(CommandGate, IgnoresAnotherMachinesCommands) {
  Gate g;
  ops::IncomingCommand c;
  c.request_id = "r1";
  c.kind = ops::CommandKind::pause;
  EXPECT_FALSE(g.gate.decide(c, g.t0).has_value()) << "no machine id";
  c.machine_id = "gantry-other";
  EXPECT_FALSE(g.gate.decide(c, g.t0).has_value());
  EXPECT_TRUE(g.controller.got.empty());
}

TEST(CommandGate, RejectsMalformedCommandsBeforeTheController) {
  Gate g;
  const auto no_id = g.send("", ops::CommandKind::stop);
  ASSERT_TRUE(no_id);
  EXPECT_EQ(no_id->outcome, Outcome::invalid);
  EXPECT_EQ(no_id->request_id, "");
  EXPECT_EQ(no_id->reason, "request_id must be 1..128 printable characters");
  EXPECT_EQ(g.send(std::string(129, 'x'), ops::CommandKind::stop)->outcome, Outcome::invalid);
  EXPECT_EQ(g.send("bad\x01id", ops::CommandKind::stop)->request_id, "") << "not usable";
  const auto start0 = g.send("start0", ops::CommandKind::start, 1, {}, 0);
  EXPECT_EQ(start0->outcome, Outcome::invalid);
  EXPECT_EQ(start0->request_id, "start0") << "answered under its usable id";
  EXPECT_EQ(start0->reason, "start needs a number of trials in 1..100000000");
  EXPECT_EQ(g.send("huge", ops::CommandKind::start, 1, {}, 1000000000000LL)->outcome,
            Outcome::invalid);
  ops::IncomingCommand unknown;
  unknown.machine_id = "gantry-sim";
  unknown.request_id = "kind";
  EXPECT_EQ(g.gate.decide(unknown, g.t0)->reason, "unknown command kind");
  EXPECT_TRUE(g.controller.got.empty());
  // Malformed ones are not remembered: a well-formed command may use the id afterwards.
  EXPECT_EQ(g.send("start0", ops::CommandKind::start, 1, {}, 5)->outcome, Outcome::refused);
}

TEST(CommandGate, AnswersARepeatedRequestIdTheSameAndActsOnce) {
  Gate g;
  const auto first = g.send("p1", ops::CommandKind::pause);
  EXPECT_EQ(first->outcome, Outcome::accepted);
  EXPECT_EQ(first->reason, "pausing");
  const auto again = g.send("p1", ops::CommandKind::pause, 2, milliseconds(10));
  EXPECT_EQ(again->outcome, Outcome::duplicate);
  EXPECT_TRUE(again->accepted);
  EXPECT_EQ(again->reason, "pausing");
  // A refusal is remembered too: re-sent, it is refused again without asking the controller.
  EXPECT_EQ(g.send("r1", ops::CommandKind::resume)->outcome, Outcome::refused);
  const auto refused_again = g.send("r1", ops::CommandKind::resume);
  EXPECT_EQ(refused_again->outcome, Outcome::duplicate);
  EXPECT_FALSE(refused_again->accepted);
  EXPECT_EQ(refused_again->reason, "not now");
  EXPECT_EQ(g.controller.got.size(), 2U);
  EXPECT_EQ(g.controller.got[0].request_id, "p1");
  EXPECT_EQ(g.controller.got[0].sender, "test");
}

TEST(CommandGate, ForgetsTheOldestAnswersBeyondItsMemory) {
  Gate g;
  const std::size_t n = CommandGate::kRepliesRemembered;
  // 50 ms apart: one token each, the bucket never runs dry.
  for (std::size_t i = 0; i <= n; ++i)
    g.send("id" + std::to_string(i), ops::CommandKind::pause, 1, milliseconds(50) * i);
  EXPECT_EQ(g.controller.got.size(), n + 1);
  const auto at = milliseconds(50) * (n + 1);
  EXPECT_EQ(g.send("id1", ops::CommandKind::pause, 1, at)->outcome, Outcome::duplicate);
  EXPECT_EQ(g.send("id0", ops::CommandKind::pause, 1, at + milliseconds(50))->outcome,
            Outcome::accepted)
      << "forgotten, so acted on again";
}

TEST(CommandGate, RateLimitsEachWriterOnItsOwn) {
  Gate g;
  const auto burst = static_cast<int>(CommandGate::kCommandBurst);
  for (int i = 0; i < burst; ++i)
    EXPECT_EQ(g.send("f" + std::to_string(i), ops::CommandKind::resume, 7)->outcome,
              Outcome::refused);
  const auto limited = g.send("f-over", ops::CommandKind::resume, 7);
  EXPECT_EQ(limited->outcome, Outcome::rate_limited);
  EXPECT_FALSE(limited->accepted);
  EXPECT_EQ(limited->reason, "too many commands: at most 20 per second from one sender");
  EXPECT_EQ(limited->request_id, "f-over");
  // Another writer at the same instant is not locked out.
  EXPECT_EQ(g.send("operator", ops::CommandKind::pause, 8)->outcome, Outcome::accepted);
  // A rate-limited command is not remembered; 50 ms later the writer has one token again.
  EXPECT_EQ(g.send("f-over", ops::CommandKind::resume, 7, milliseconds(40))->outcome,
            Outcome::rate_limited);
  EXPECT_EQ(g.send("f-over", ops::CommandKind::resume, 7, milliseconds(95))->outcome,
            Outcome::refused);
  EXPECT_EQ(g.send("f-next", ops::CommandKind::resume, 7, milliseconds(96))->outcome,
            Outcome::rate_limited);
  // The bucket holds at most a burst, however long the writer was quiet.
  int taken = 0;
  for (int i = 0; i < 3 * burst; ++i) {
    const auto r =
        g.send("later" + std::to_string(i), ops::CommandKind::resume, 7, std::chrono::seconds(60));
    taken += r->outcome == Outcome::refused ? 1 : 0;
  }
  EXPECT_EQ(taken, burst);
  EXPECT_EQ(g.controller.got.size(), static_cast<std::size_t>(2 * burst + 2));
}

TEST(CommandGate, ThrottlesRejectionsInTheLogAndSaysHowManyItLeftOut) {
  CapturedLog log;
  Gate g;
  for (int i = 0; i < 100; ++i) g.send("", ops::CommandKind::stop, 3, {}, 0, "flooder");
  EXPECT_EQ(log.count("rejected as malformed"), static_cast<std::size_t>(5));
  EXPECT_EQ(log.count("more rejected"), 0U) << "not before the second is over";
  // Accepted commands are always logged, even while the writer's rejections are throttled.
  g.send("ok", ops::CommandKind::pause, 3, milliseconds(10), 0, "flooder");
  EXPECT_EQ(log.count("command pause from 'flooder' (ok): accepted: pausing"), 1U);
  g.gate.roll(g.t0 + milliseconds(500));
  EXPECT_EQ(log.count("more rejected"), 0U);
  g.gate.roll(g.t0 + milliseconds(1000));
  EXPECT_EQ(log.count("... and 95 more rejected commands from 'flooder' in 1.0 s, not logged"), 1U)
      << log.text();
  // A new second: five lines again.
  for (int i = 0; i < 10; ++i)
    g.send("", ops::CommandKind::stop, 3, milliseconds(1100), 0, "flooder");
  EXPECT_EQ(log.count("rejected as malformed"), static_cast<std::size_t>(10));
  g.gate.roll(g.t0 + milliseconds(1200), true);
  EXPECT_EQ(log.count("... and 5 more rejected commands from 'flooder'"), 1U) << log.text();
}

TEST(CommandGate, EachWriterHasItsOwnShareOfTheLog) {
  CapturedLog log;
  Gate g;
  for (int i = 0; i < 10; ++i) g.send("", ops::CommandKind::stop, 1, {}, 0, "a");
  for (int i = 0; i < 10; ++i) g.send("", ops::CommandKind::stop, 2, {}, 0, "b");
  EXPECT_EQ(log.count("command from 'a'"), 5U);
  EXPECT_EQ(log.count("command from 'b'"), 5U);
}

TEST(CommandGate, APeersTextReachesTheLogCutShortAndWithoutLineBreaks) {
  CapturedLog log;
  Gate g;
  const std::string forged = "x\n12:00:00.000 info: state Finished (trial 50)";
  g.send("p", ops::CommandKind::pause, 1, {}, 0, forged.c_str());
  EXPECT_EQ(log.count("command pause from 'x?12:00:00.000 info: state Finished (trial 50)'"), 1U)
      << log.text();
  EXPECT_EQ(g.controller.got.at(0).sender, "x?12:00:00.000 info: state Finished (trial 50)");
  EXPECT_EQ(ops::loggable(std::string(100, 'z').c_str()), std::string(64, 'z') + "...");
  EXPECT_EQ(ops::loggable("a\x7f\tb"), "a??b");
  EXPECT_EQ(ops::loggable(nullptr), "");
}

TEST(CommandGate, ForgetsTheWriterHeardLeastRecentlyAndFlushesItsLog) {
  CapturedLog log;
  Gate g;
  for (int i = 0; i < 7; ++i) g.send("", ops::CommandKind::stop, 1000, {}, 0, "first");
  for (std::uint64_t w = 0; w + 1 < CommandGate::kWritersRemembered; ++w)
    g.send("w" + std::to_string(w), ops::CommandKind::pause, w, milliseconds(1));
  EXPECT_EQ(log.count("more rejected commands from 'first'"), 0U);
  g.send("new", ops::CommandKind::pause, 5000, milliseconds(2));
  EXPECT_EQ(log.count("... and 2 more rejected commands from 'first'"), 1U) << log.text();
}

TEST(LogThrottle, FiveLinesASecond) {
  CapturedLog log;
  const auto t0 = Clock::now();
  ops::LogThrottle t("failed DDS writes", t0);
  int allowed = 0;
  for (int i = 0; i < 8; ++i) allowed += t.allow(t0 + milliseconds(i)) ? 1 : 0;
  EXPECT_EQ(allowed, ops::LogThrottle::kLinesPerSecond);
  EXPECT_TRUE(t.allow(t0 + milliseconds(1001))) << "a new second";
  EXPECT_EQ(log.count("... and 3 more failed DDS writes in 1.0 s"), 1U) << log.text();
}

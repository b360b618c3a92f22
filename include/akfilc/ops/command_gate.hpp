#pragma once
// What stands between an operator's command and the controller, apart from any transport (the
// DDS side is ops::StatusService): another machine's command is ignored; a malformed one is
// rejected before anything else; a request id answered before gets the same answer again and is
// not acted on twice; at most 20 commands a second are taken from each writer (a token bucket
// per writer, so that one flooding client cannot lock the operators' tools out); the log gets
// every accepted command and at most a few rejections a second from each writer, and a peer's
// text reaches it cut short and without control characters.
//
// Not thread-safe: one thread (the DDS thread) decides every command. Times are passed in, so
// that tests can step the clock.

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>

#include <akfilc/daemon/controller.hpp>

namespace akfilc::ops {

enum class CommandKind : std::uint8_t { start, pause, resume, stop, reset_learning, reset_fault };

/// "start", "pause", ..., "reset-fault" (as akf-ilc-ctl spells them).
const char* to_string(CommandKind k) noexcept;

struct Command {
  CommandKind kind = CommandKind::stop;
  std::int64_t trials = 0;  ///< start only
  std::string sender;
  std::string request_id;
};

/// Runs on the deciding thread: must decide quickly and never block on the loop.
using CommandHandler = std::function<daemon::CommandResult(const Command&)>;

/// A command as it arrived, nothing checked yet (a peer may send anything).
struct IncomingCommand {
  const char* machine_id = nullptr;
  const char* request_id = nullptr;
  const char* sender = nullptr;
  std::optional<CommandKind> kind;  ///< empty: a kind this daemon does not know
  std::int64_t trials = 0;
  std::uint64_t writer = 0;  ///< who wrote it (e.g. a DDS publication handle): the rate limit's key
};

/// How a command ended, for the counters.
enum class Outcome : std::uint8_t { accepted, invalid, refused, rate_limited, duplicate };

/// The answer to send back.
struct GateReply {
  std::string request_id;  ///< "" when the command had no usable one
  bool accepted = false;
  std::string reason;
  Outcome outcome = Outcome::invalid;
};

/// At most kLinesPerSecond lines a second; how many were left out is said in one line once the
/// second is over (roll() is to be called regularly).
class LogThrottle {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr int kLinesPerSecond = 5;

  explicit LogThrottle(std::string what, Clock::time_point now = Clock::now())
      : what_(std::move(what)), start_(now) {}
  /// What is left out, for the summary line, e.g. "rejected commands from 'x'".
  void describe(std::string what) { what_ = std::move(what); }
  bool allow(Clock::time_point now = Clock::now());
  /// `force`: say what was left out now (the throttle is about to go).
  void roll(Clock::time_point now = Clock::now(), bool force = false);

 private:
  std::string what_;
  Clock::time_point start_;
  int lines_ = 0;
  std::uint64_t suppressed_ = 0;
};

class CommandGate {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr double kCommandsPerSecond = 20.0;
  static constexpr double kCommandBurst = 20.0;
  static constexpr std::size_t kWritersRemembered = 64;  ///< beyond: the least recently heard goes
  static constexpr std::size_t kRepliesRemembered = 256;
  static constexpr std::size_t kMaxRequestId = 128;
  static constexpr std::int64_t kMaxStartTrials = 100000000;  ///< as Controller::request_start

  CommandGate(std::string machine_id, CommandHandler handler)
      : machine_id_(std::move(machine_id)), handler_(std::move(handler)) {}

  /// Empty for another machine's command (not answered); else the reply, after the handler has
  /// been asked if the command got that far.
  std::optional<GateReply> decide(const IncomingCommand& c, Clock::time_point now = Clock::now());
  /// Says what the writers' throttles left out once their second is over; `force`: now.
  void roll(Clock::time_point now = Clock::now(), bool force = false);

 private:
  /// What is kept per writer: its token bucket and its share of the log.
  struct Writer {
    double tokens = kCommandBurst;
    Clock::time_point last;
    LogThrottle log{"rejected commands"};
    std::string sender;  ///< the last sender name it gave (as logged)
  };

  Writer& writer_state(std::uint64_t writer, const std::string& sender, Clock::time_point now);
  static bool take_token(Writer& w, Clock::time_point now);
  GateReply handled(const IncomingCommand& c, const std::string& sender, Writer& w,
                    Clock::time_point now);
  void remember(const GateReply& r);

  std::string machine_id_;
  CommandHandler handler_;
  std::map<std::uint64_t, Writer> writers_;
  std::map<std::string, std::pair<bool, std::string>> replies_;  ///< by request id
  std::deque<std::string> order_;                                ///< of replies_, oldest first
};

/// Why a command is malformed, or nullptr if it is well formed (what the controller then makes of
/// it is the controller's business).
const char* malformed(const IncomingCommand& c) noexcept;
bool valid_request_id(const char* s) noexcept;
/// A peer's text for the log: at most `max` bytes, control characters as '?'.
std::string loggable(const char* s, std::size_t max = 64);

}  // namespace akfilc::ops

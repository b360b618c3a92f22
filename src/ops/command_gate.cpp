#include <algorithm>
#include <cstring>

#include <spdlog/spdlog.h>

#include <akfilc/ops/command_gate.hpp>

namespace akfilc::ops {

const char* to_string(CommandKind k) noexcept {
  switch (k) {
    case CommandKind::start:
      return "start";
    case CommandKind::pause:
      return "pause";
    case CommandKind::resume:
      return "resume";
    case CommandKind::stop:
      return "stop";
    case CommandKind::reset_learning:
      return "reset-learning";
    case CommandKind::reset_fault:
      return "reset-fault";
  }
  return "?";
}

bool valid_request_id(const char* s) noexcept {
  if (s == nullptr || *s == '\0') return false;
  const std::size_t n = strnlen(s, CommandGate::kMaxRequestId + 1);
  if (n > CommandGate::kMaxRequestId) return false;
  return std::all_of(s, s + n, [](char c) { return c >= 0x20 && c < 0x7f; });
}

const char* malformed(const IncomingCommand& c) noexcept {
  if (!valid_request_id(c.request_id)) return "request_id must be 1..128 printable characters";
  // A kind beyond the IDL's: Cyclone's own (de)serialiser refuses it, a peer's library may not.
  if (!c.kind) return "unknown command kind";
  if (*c.kind == CommandKind::start && (c.trials < 1 || c.trials > CommandGate::kMaxStartTrials))
    return "start needs a number of trials in 1..100000000";
  return nullptr;
}

std::string loggable(const char* s, std::size_t max) {
  if (s == nullptr) return {};
  const std::size_t n = strnlen(s, max + 1);
  std::string out(s, std::min(n, max));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  if (n > max) out += "...";
  return out;
}

bool LogThrottle::allow(Clock::time_point now) {
  roll(now);
  if (lines_ < kLinesPerSecond) {
    ++lines_;
    return true;
  }
  ++suppressed_;
  return false;
}

void LogThrottle::roll(Clock::time_point now, bool force) {
  if (!force && now - start_ < std::chrono::seconds(1)) return;
  if (suppressed_ > 0) {
    spdlog::warn("... and {} more {} in {:.1f} s, not logged (counted on akfilc/loop_stats)",
                 suppressed_, what_, std::chrono::duration<double>(now - start_).count());
  }
  start_ = now;
  lines_ = 0;
  suppressed_ = 0;
}

std::optional<GateReply> CommandGate::decide(const IncomingCommand& c, Clock::time_point now) {
  // Another machine's command is none of our business (one domain, many gantries).
  if (c.machine_id == nullptr || machine_id_ != c.machine_id) return std::nullopt;
  const std::string sender = loggable(c.sender);
  Writer& w = writer_state(c.writer, sender, now);
  if (const char* why = malformed(c)) {
    // Answered under its request id when it has a usable one, so that its sender learns why.
    if (w.log.allow(now)) {
      spdlog::warn("command from '{}' ({}) rejected as malformed: {}", sender,
                   loggable(c.request_id), why);
    }
    return GateReply{valid_request_id(c.request_id) ? c.request_id : "", false, why,
                     Outcome::invalid};
  }
  const std::string id = c.request_id;
  if (const auto seen = replies_.find(id); seen != replies_.end()) {
    // A re-sent command (the sender missed our reply): answer the same, act once.
    return GateReply{id, seen->second.first, seen->second.second, Outcome::duplicate};
  }
  if (!take_token(w, now)) {
    if (w.log.allow(now)) {
      spdlog::warn("command {} from '{}' ({}) rejected: more than 20 a second from its writer",
                   to_string(*c.kind), sender, id);
    }
    return GateReply{id, false, "too many commands: at most 20 per second from one sender",
                     Outcome::rate_limited};
  }
  GateReply r = handled(c, sender, w, now);
  remember(r);
  return r;
}

GateReply CommandGate::handled(const IncomingCommand& c, const std::string& sender, Writer& w,
                               Clock::time_point now) {
  Command cmd;
  cmd.request_id = c.request_id;
  cmd.sender = sender;
  cmd.trials = c.trials;
  cmd.kind = *c.kind;
  const daemon::CommandResult res = handler_(cmd);
  // Every accepted command is logged; refusals as far as the throttle lets them.
  if (res.accepted || w.log.allow(now)) {
    const bool start = cmd.kind == CommandKind::start;
    spdlog::info("command {}{}{} from '{}' ({}): {}{}", to_string(cmd.kind),
                 start ? " " + std::to_string(cmd.trials) : "", start ? " trials" : "", sender,
                 cmd.request_id, res.accepted ? "accepted" : "REJECTED",
                 res.reason.empty() ? "" : ": " + res.reason);
  }
  return GateReply{cmd.request_id, res.accepted, res.reason,
                   res.accepted ? Outcome::accepted : Outcome::refused};
}

void CommandGate::remember(const GateReply& r) {
  replies_[r.request_id] = {r.accepted, r.reason};
  order_.push_back(r.request_id);
  if (order_.size() > kRepliesRemembered) {
    replies_.erase(order_.front());
    order_.pop_front();
  }
}

CommandGate::Writer& CommandGate::writer_state(std::uint64_t writer, const std::string& sender,
                                               Clock::time_point now) {
  auto it = writers_.find(writer);
  if (it == writers_.end()) {
    if (writers_.size() >= kWritersRemembered) {
      // Forget the writer heard least recently (gone, or idle long enough to have a full bucket
      // again anyway).
      const auto oldest = std::min_element(
          writers_.begin(), writers_.end(),
          [](const auto& a, const auto& b) { return a.second.last < b.second.last; });
      oldest->second.log.roll(now, true);
      writers_.erase(oldest);
    }
    Writer w;
    w.last = now;
    w.log = LogThrottle("rejected commands", now);
    it = writers_.emplace(writer, std::move(w)).first;
  }
  Writer& w = it->second;
  if (w.sender != sender) {
    w.sender = sender;
    w.log.describe("rejected commands from '" + sender + "'");
  }
  return w;
}

bool CommandGate::take_token(Writer& w, Clock::time_point now) {
  w.tokens =
      std::min(kCommandBurst,
               w.tokens + kCommandsPerSecond * std::chrono::duration<double>(now - w.last).count());
  w.last = now;
  if (w.tokens < 1.0) return false;
  w.tokens -= 1.0;
  return true;
}

void CommandGate::roll(Clock::time_point now, bool force) {
  for (auto& [writer, w] : writers_) w.log.roll(now, force);
}

}  // namespace akfilc::ops

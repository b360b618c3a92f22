#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <utility>

#include <spdlog/spdlog.h>

#include <akfilc/dds/domain.hpp>
#include <akfilc/ops/status_service.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::ops {

namespace {

using Clock = std::chrono::steady_clock;
using Bins = runtime::LatencyHistogram::Bins;

constexpr std::size_t kQueueMax = 256;
constexpr std::size_t kRepliesRemembered = 256;
// A token bucket per DDS writer: a flood is refused, not queued, and one flooding client does not
// use up the operators' commands (each akf-ilc-ctl is a writer of its own).
constexpr double kCommandsPerSecond = 20.0;
constexpr double kCommandBurst = 20.0;
constexpr std::size_t kWritersRemembered = 64;  // beyond: the least recently heard is forgotten
constexpr std::size_t kMaxRequestId = 128;
constexpr std::int64_t kMaxStartTrials = 100000000;  // as daemon::Controller::request_start
// Commands handled per round of the DDS thread, before the queued samples and the statistics get
// their turn: a flood must not hold back the status of the trials.
constexpr int kCommandsPerRound = 64;
constexpr int kLogLinesPerSecond = 5;  // rejected commands and failed writes; the rest counted
// At exit the final samples are waited for (run()), at most kFinalAcks in all; after that a
// reliable writer with samples a reader has not acknowledged lingers WriterLingerDuration, 1 s
// each by Cyclone's default: a stopped or stuck monitor held the daemon's exit up for 3 s. The
// daemon's DDS configuration file may set it otherwise.
constexpr auto kFinalAcks = std::chrono::milliseconds(300);
constexpr const char* kDdsDefaults =
    R"(<CycloneDDS><Domain Id="any"><Internal><WriterLingerDuration>100ms</WriterLingerDuration>)"
    R"(</Internal></Domain></CycloneDDS>)";

akfilc_dds_Lifecycle to_dds(daemon::Lifecycle s) noexcept {
  switch (s) {
    case daemon::Lifecycle::init:
      return akfilc_dds_INIT;
    case daemon::Lifecycle::connecting:
      return akfilc_dds_CONNECTING;
    case daemon::Lifecycle::idle:
      return akfilc_dds_IDLE;
    case daemon::Lifecycle::homing:
      return akfilc_dds_HOMING;
    case daemon::Lifecycle::running:
      return akfilc_dds_RUNNING;
    case daemon::Lifecycle::learning:
      return akfilc_dds_LEARNING;
    case daemon::Lifecycle::finished:
      return akfilc_dds_FINISHED;
    case daemon::Lifecycle::fault:
      return akfilc_dds_FAULT;
    case daemon::Lifecycle::stopped:
      return akfilc_dds_STOPPED;
    case daemon::Lifecycle::paused:
      return akfilc_dds_PAUSED;
  }
  return akfilc_dds_INIT;
}

/// A window of the loop's statistics: what changed between two copies.
struct StatsCopy {
  Bins wakeup{};
  Bins exec{};
  std::uint64_t cycles = 0, overruns = 0, missing = 0, rejected = 0, saturations = 0;
  std::int64_t exec_sum_ns = 0;
  std::int64_t exec_max_ns = 0;
  std::int64_t wakeup_max_ns = 0;

  void take(const runtime::LoopStats& s) {
    s.wakeup.copy_to(wakeup);
    s.exec.copy_to(exec);
    cycles = s.cycles.load(std::memory_order_relaxed);
    overruns = s.overruns.load(std::memory_order_relaxed);
    missing = s.missing_feedback.load(std::memory_order_relaxed);
    rejected = s.rejected_samples.load(std::memory_order_relaxed);
    saturations = s.saturations.load(std::memory_order_relaxed);
    exec_sum_ns = s.exec_sum_ns.load(std::memory_order_relaxed);
    exec_max_ns = s.exec_max_ns.load(std::memory_order_relaxed);
    wakeup_max_ns = s.wakeup.max_ns();
  }
};

akfilc_dds_LoopWindow window(const StatsCopy& now, const StatsCopy* before) {
  akfilc_dds_LoopWindow w{};
  Bins wake = now.wakeup;
  Bins exec = now.exec;
  StatsCopy zero;
  const StatsCopy& b = before != nullptr ? *before : zero;
  for (std::size_t i = 0; i < wake.size(); ++i) {
    wake[i] -= std::min(wake[i], b.wakeup[i]);
    exec[i] -= std::min(exec[i], b.exec[i]);
  }
  w.wakeup_p50_us = runtime::LatencyHistogram::quantile_us(wake, 0.5);
  w.wakeup_p99_us = runtime::LatencyHistogram::quantile_us(wake, 0.99);
  w.cycles = now.cycles - b.cycles;
  w.overruns = now.overruns - b.overruns;
  w.missing_feedback = now.missing - b.missing;
  w.rejected_samples = now.rejected - b.rejected;
  w.saturations = now.saturations - b.saturations;
  w.exec_avg_us = w.cycles > 0 ? static_cast<double>(now.exec_sum_ns - b.exec_sum_ns) /
                                     static_cast<double>(w.cycles) / 1e3
                               : 0.0;
  if (before == nullptr) {
    // Since start the exact maxima are known.
    w.wakeup_max_us = static_cast<double>(now.wakeup_max_ns) / 1e3;
    w.exec_max_us = static_cast<double>(now.exec_max_ns) / 1e3;
  } else {
    // For a window only the histogram's bin edge (1 us resolution below 1 ms).
    w.wakeup_max_us = runtime::LatencyHistogram::max_us(wake);
    w.exec_max_us = runtime::LatencyHistogram::max_us(exec);
  }
  return w;
}

/// Sequences of the generated C types: set from a std::vector or Eigen vector, owned by the sample.
template <typename Seq>
void set_seq(Seq& seq, const double* data, std::size_t n, bool bounded_16) {
  if (bounded_16) n = std::min<std::size_t>(n, 16);
  seq._maximum = static_cast<std::uint32_t>(n);
  seq._length = static_cast<std::uint32_t>(n);
  seq._buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(n, 1)));
  if (n > 0) std::memcpy(seq._buffer, data, sizeof(double) * n);
  seq._release = true;
}

bool valid_request_id(const char* s) {
  if (s == nullptr || *s == '\0') return false;
  const std::size_t n = strnlen(s, kMaxRequestId + 1);
  if (n > kMaxRequestId) return false;
  return std::all_of(s, s + n, [](char c) { return c >= 0x20 && c < 0x7f; });
}

/// Why a command is malformed, or nullptr if it is well formed (what the controller then makes
/// of it is the controller's business).
const char* malformed(const akfilc_dds_Command& c) {
  if (!valid_request_id(c.request_id)) return "request_id must be 1..128 printable characters";
  switch (c.kind) {
    case akfilc_dds_START:
      if (c.trials < 1 || c.trials > kMaxStartTrials)
        return "start needs a number of trials in 1..100000000";
      return nullptr;
    case akfilc_dds_PAUSE:
    case akfilc_dds_RESUME:
    case akfilc_dds_STOP:
    case akfilc_dds_RESET_LEARNING:
    case akfilc_dds_RESET_FAULT:
      return nullptr;
  }
  // Cyclone's own (de)serialiser refuses an enum beyond the IDL's, so this is for a peer whose
  // library does not.
  return "unknown command kind";
}

/// A remote peer's text for the log: at most `max` bytes, control characters as '?', so that a
/// sender cannot forge log lines or fill the journal.
std::string loggable(const char* s, std::size_t max = 64) {
  if (s == nullptr) return {};
  const std::size_t n = strnlen(s, max + 1);
  std::string out(s, std::min(n, max));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  if (n > max) out += "...";
  return out;
}

/// At most kLogLinesPerSecond lines a second; how many were left out is said in one line once
/// the second is over (roll() is called on every round of the DDS thread).
class LogThrottle {
 public:
  explicit LogThrottle(std::string what) : what_(std::move(what)) {}
  /// What is left out, for the summary line, e.g. "rejected commands from 'x'".
  void describe(std::string what) { what_ = std::move(what); }
  bool allow() {
    roll();
    if (lines_ < kLogLinesPerSecond) {
      ++lines_;
      return true;
    }
    ++suppressed_;
    return false;
  }
  /// `force`: say what was left out now (the throttle is about to go).
  void roll(bool force = false) {
    const auto now = Clock::now();
    if (!force && now - start_ < std::chrono::seconds(1)) return;
    if (suppressed_ > 0) {
      spdlog::warn("... and {} more {} in {:.1f} s, not logged (counted on akfilc/loop_stats)",
                   suppressed_, what_, std::chrono::duration<double>(now - start_).count());
    }
    start_ = now;
    lines_ = 0;
    suppressed_ = 0;
  }

 private:
  std::string what_;
  Clock::time_point start_ = Clock::now();
  int lines_ = 0;
  std::uint64_t suppressed_ = 0;
};

}  // namespace

struct StatusService::Impl {
  Impl(const daemon::DaemonConfig& config, const runtime::LoopStats& s, CommandHandler h,
       std::string v)
      : cfg(config),
        stats(s),
        handler(std::move(h)),
        version(std::move(v)),
        participant(config.dds.domain_id, config.dds.config_file, kDdsDefaults) {
    const dds_entity_t p = participant.get();
    w_state = dds::create_writer(p, dds::TopicKind::state);
    w_status = dds::create_writer(p, dds::TopicKind::trial_status);
    w_loop = dds::create_writer(p, dds::TopicKind::loop_stats);
    w_trace = dds::create_writer(p, dds::TopicKind::trace);
    w_reply = dds::create_writer(p, dds::TopicKind::command_reply);
    r_command = dds::create_reader(p, dds::TopicKind::command);
    waitset = dds::check(dds_create_waitset(p), "waitset");
    wake = dds::check(dds_create_guardcondition(p), "guard condition");
    commands_ready =
        dds::check(dds_create_readcondition(r_command, DDS_ANY_STATE), "read condition");
    dds::check(dds_waitset_attach(waitset, wake, wake), "attach");
    dds::check(dds_waitset_attach(waitset, commands_ready, commands_ready), "attach");
    last_trial_stats.take(stats);
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stopping = true;
    }
    dds_set_guardcondition(wake, true);
    if (thread.joinable()) thread.join();
  }

  // -- queue (main thread side) --
  struct Item {
    enum class Kind { state, trial } kind = Kind::state;
    StateSnapshot state;
    daemon::TrialReport report;
    std::vector<daemon::Controller::Trace> traces;
  };

  void push(Item&& item) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (queue.size() >= kQueueMax) {
        // Full (the network is stuck): drop the oldest. The writer side never waits.
        queue.pop_front();
        ++counters.dropped;
      }
      queue.push_back(std::move(item));
    }
    dds_set_guardcondition(wake, true);
  }

  // -- DDS thread --
  void run() {
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(cfg.dds.stats_period));
    auto next_stats = Clock::now();
    while (true) {
      const auto now = Clock::now();
      if (now >= next_stats) {
        write_loop_stats(last_trial_index);
        next_stats = now + period;
      }
      const auto wait_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(next_stats - Clock::now()).count();
      dds_attach_t triggered[2];
      dds_waitset_wait(waitset, triggered, 2, std::max<std::int64_t>(wait_ns, 0));
      dds_set_guardcondition(wake, false);
      take_commands();
      for (auto& [handle, w] : writers) w.log.roll();
      write_errors_logged.roll();
      std::deque<Item> items;
      bool stop = false;
      {
        std::lock_guard<std::mutex> lock(mutex);
        items.swap(queue);
        stop = stopping;
      }
      for (auto& it : items) {
        if (it.kind == Item::Kind::state) {
          write_state(it.state);
        } else {
          write_trial(it.report, it.traces);
        }
      }
      if (stop) break;
    }
    // The final statistics and counters; let reliable readers have them and the final state
    // before the participant goes (a reader that does not acknowledge costs these timeouts).
    write_loop_stats(last_trial_index);
    for (auto& [handle, w] : writers) w.log.roll(true);
    write_errors_logged.roll(true);
    const auto deadline = Clock::now() + kFinalAcks;
    for (const dds_entity_t w : {w_state, w_status, w_loop}) {
      const auto left =
          std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - Clock::now());
      dds_wait_for_acks(w, std::max<dds_duration_t>(left.count(), 0));
    }
  }

  void count(std::uint64_t ServiceCounters::*field) {
    std::lock_guard<std::mutex> lock(mutex);
    ++(counters.*field);
  }

  void count_written(dds_return_t rc, const char* what) {
    if (rc < 0) {
      count(&ServiceCounters::write_errors);
      if (write_errors_logged.allow())
        spdlog::warn("DDS write of {} failed: {}", what, dds_strretcode(rc));
      return;
    }
    count(&ServiceCounters::written);
  }

  void write_state(const StateSnapshot& s) {
    akfilc_dds_ControllerState m{};
    m.machine_id = dds::dup(cfg.machine_id);
    m.state = to_dds(s.state);
    m.trial = s.trial;
    m.trials_planned = s.trials_planned;
    m.paused = s.paused;
    m.fault = dds::dup(s.fault == daemon::FaultReason::none ? "" : daemon::to_string(s.fault));
    m.fault_axis = s.fault_axis;
    m.emcy_code = s.emcy_code;
    m.fault_value = s.fault_value;
    m.config_hash = daemon::learning_hash(cfg);
    m.version = dds::dup(version);
    m.stamp_ns = runtime::realtime_ns();
    published_state = m.state;  // what a command's reply reports
    count_written(dds_write(w_state, &m), "the controller state");
    akfilc_dds_ControllerState_free(&m, DDS_FREE_CONTENTS);
  }

  void write_trial(const daemon::TrialReport& r,
                   const std::vector<daemon::Controller::Trace>& traces) {
    for (std::size_t j = 0; j < cfg.axes.size(); ++j) {
      akfilc_dds_TrialStatus m{};
      m.machine_id = dds::dup(cfg.machine_id);
      m.axis = dds::dup(cfg.axes[j].name);
      m.trial = r.trial;
      m.learned = r.learned;
      m.mae = j < r.mae.size() ? r.mae[j] : std::nan("");
      const daemon::AxisReport a = j < r.axes.size() ? r.axes[j] : daemon::AxisReport{};
      m.rms = a.rms;
      m.max_error = a.max_error;
      set_seq(m.theta, a.theta.data(), a.theta.size(), true);
      set_seq(m.theta_std, a.theta_std.data(), a.theta_std.size(), true);
      m.predictor = dds::dup(j < r.predictor.size() ? r.predictor[j] : "");
      m.contraction = a.contraction;
      m.solve_ms = a.solve_ms;
      m.saturations = a.saturations;
      m.rejected_samples = a.bad_samples;
      m.trial_end_ns = r.end_realtime_ns;
      m.stamp_ns = runtime::realtime_ns();
      count_written(dds_write(w_status, &m), "a trial status");
      akfilc_dds_TrialStatus_free(&m, DDS_FREE_CONTENTS);
    }
    last_trial_index = r.trial;
    write_loop_stats(r.trial, true);
    if (!cfg.dds.traces) return;
    for (std::size_t j = 0; j < traces.size() && j < cfg.axes.size(); ++j) {
      const auto& t = traces[j];
      if (t.trial != r.trial) continue;  // already overwritten by a later trial
      akfilc_dds_TrialTrace m{};
      m.machine_id = dds::dup(cfg.machine_id);
      m.axis = dds::dup(cfg.axes[j].name);
      m.trial = t.trial;
      m.period = cfg.trial.period;
      const Eigen::VectorXd e = t.r - t.y;
      set_seq(m.r, t.r.data(), static_cast<std::size_t>(t.r.size()), false);
      set_seq(m.y, t.y.data(), static_cast<std::size_t>(t.y.size()), false);
      set_seq(m.u, t.u.data(), static_cast<std::size_t>(t.u.size()), false);
      set_seq(m.e, e.data(), static_cast<std::size_t>(e.size()), false);
      count_written(dds_write(w_trace, &m), "a trace");
      akfilc_dds_TrialTrace_free(&m, DDS_FREE_CONTENTS);
    }
  }

  void write_loop_stats(std::int64_t trial, bool trial_ended = false) {
    StatsCopy now;
    now.take(stats);
    akfilc_dds_LoopStats m{};
    m.machine_id = dds::dup(cfg.machine_id);
    m.trial = trial;
    m.since_start = window(now, nullptr);
    m.last_trial = window(now, &last_trial_stats);
    if (trial_ended) {
      last_window = m.last_trial;
      last_trial_stats = now;
    } else {
      m.last_trial = last_window;  // the window of the last completed trial, unchanged
    }
    m.stamp_ns = runtime::realtime_ns();
    {
      std::lock_guard<std::mutex> lock(mutex);
      m.service.commands = counters.commands;
      m.service.accepted = counters.accepted;
      m.service.rejected_invalid = counters.rejected_invalid;
      m.service.rejected_refused = counters.rejected_refused;
      m.service.rate_limited = counters.rate_limited;
      m.service.duplicates = counters.duplicates;
      m.service.ignored = counters.ignored;
      m.service.samples_written = counters.written;
      m.service.samples_dropped = counters.dropped;
      m.service.write_errors = counters.write_errors;
    }
    count_written(dds_write(w_loop, &m), "the loop statistics");
    akfilc_dds_LoopStats_free(&m, DDS_FREE_CONTENTS);
  }

  /// How a command ended, for the counters.
  enum class Outcome { accepted, invalid, refused, rate_limited, duplicate };

  void reply(const std::string& request_id, bool accepted, const std::string& reason,
             Outcome outcome, bool remember) {
    akfilc_dds_CommandReply m{};
    m.machine_id = dds::dup(cfg.machine_id);
    m.request_id = dds::dup(request_id);
    m.accepted = accepted;
    m.reason = dds::dup(reason);
    // The state as last published, i.e. what the operator saw when the command was decided.
    m.state = published_state;
    count_written(dds_write(w_reply, &m), "a command reply");
    // Each request id is an instance: unregistered at once, so that neither this writer nor any
    // reader (a monitor running for months) keeps one per command ever answered. The reply is
    // delivered before the unregistration (one writer, reliable, in order); a duplicate's reply
    // registers it again.
    dds_unregister_instance(w_reply, &m);
    akfilc_dds_CommandReply_free(&m, DDS_FREE_CONTENTS);
    std::lock_guard<std::mutex> lock(mutex);
    ++counters.commands;
    switch (outcome) {
      case Outcome::accepted:
        ++counters.accepted;
        break;
      case Outcome::invalid:
        ++counters.rejected_invalid;
        break;
      case Outcome::refused:
        ++counters.rejected_refused;
        break;
      case Outcome::rate_limited:
        ++counters.rate_limited;
        break;
      case Outcome::duplicate:
        ++counters.duplicates;
        break;
    }
    if (remember) {
      replies[request_id] = {accepted, reason};
      order.push_back(request_id);
      if (order.size() > kRepliesRemembered) {
        replies.erase(order.front());
        order.pop_front();
      }
    }
  }

  /// What is kept per remote command writer: its token bucket and its share of the log.
  struct Writer {
    double tokens = kCommandBurst;
    Clock::time_point last;
    LogThrottle log{"rejected commands"};
    std::string sender;  ///< the last sender name it gave (as logged)
  };

  Writer& writer_state(dds_instance_handle_t handle, const std::string& sender) {
    auto it = writers.find(handle);
    if (it == writers.end()) {
      if (writers.size() >= kWritersRemembered) {
        // Forget the writer heard least recently (gone, or idle long enough to have a full
        // bucket again anyway).
        const auto oldest = std::min_element(
            writers.begin(), writers.end(),
            [](const auto& a, const auto& b) { return a.second.last < b.second.last; });
        oldest->second.log.roll(true);
        writers.erase(oldest);
      }
      it = writers.emplace(handle, Writer{}).first;
      it->second.last = Clock::now();
    }
    Writer& w = it->second;
    if (w.sender != sender) {
      w.sender = sender;
      w.log.describe("rejected commands from '" + sender + "'");
    }
    return w;
  }

  /// A token of the writer's bucket, if it has one left.
  static bool take_token(Writer& w) {
    const auto now = Clock::now();
    w.tokens =
        std::min(kCommandBurst, w.tokens + kCommandsPerSecond *
                                               std::chrono::duration<double>(now - w.last).count());
    w.last = now;
    if (w.tokens < 1.0) return false;
    w.tokens -= 1.0;
    return true;
  }

  void take_commands() {
    constexpr int kMax = 16;
    void* samples[kMax] = {};
    dds_sample_info_t infos[kMax];
    // At most kCommandsPerRound: the read condition stays triggered while more are waiting, so
    // the next round comes at once, after the queue has been written.
    for (int taken = 0; taken < kCommandsPerRound;) {
      const dds_return_t n = dds_take(r_command, samples, infos, kMax, kMax);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        handle(*static_cast<const akfilc_dds_Command*>(samples[i]), infos[i].publication_handle);
      }
      dds_return_loan(r_command, samples, n);
      taken += n;
      if (n < kMax) break;
    }
  }

  void handle(const akfilc_dds_Command& c, dds_instance_handle_t writer) {
    // Another machine's command is none of our business (one domain, many gantries).
    if (c.machine_id == nullptr || cfg.machine_id != c.machine_id) {
      count(&ServiceCounters::ignored);
      return;
    }
    const std::string sender = loggable(c.sender);
    Writer& w = writer_state(writer, sender);
    if (const char* why = malformed(c)) {
      // Answered under its request id when it has a usable one, so that its sender learns why.
      const std::string id = valid_request_id(c.request_id) ? c.request_id : "";
      if (w.log.allow()) {
        spdlog::warn("command from '{}' ({}) rejected as malformed: {}", sender,
                     loggable(c.request_id), why);
      }
      reply(id, false, why, Outcome::invalid, false);
      return;
    }
    const std::string id = c.request_id;
    {
      std::unique_lock<std::mutex> lock(mutex);
      const auto seen = replies.find(id);
      if (seen != replies.end()) {
        // A re-sent command (the sender missed our reply): answer the same, act once.
        const auto [accepted, reason] = seen->second;
        lock.unlock();
        reply(id, accepted, reason, Outcome::duplicate, false);
        return;
      }
    }
    if (!take_token(w)) {
      if (w.log.allow()) {
        spdlog::warn("command {} from '{}' ({}) rejected: more than 20 a second from its writer",
                     dds::to_string(c.kind), sender, id);
      }
      reply(id, false, "too many commands: at most 20 per second from one sender",
            Outcome::rate_limited, false);
      return;
    }
    Command cmd;
    cmd.request_id = id;
    cmd.sender = sender;
    cmd.trials = c.trials;
    switch (c.kind) {
      case akfilc_dds_START:
        cmd.kind = CommandKind::start;
        break;
      case akfilc_dds_PAUSE:
        cmd.kind = CommandKind::pause;
        break;
      case akfilc_dds_RESUME:
        cmd.kind = CommandKind::resume;
        break;
      case akfilc_dds_STOP:
        cmd.kind = CommandKind::stop;
        break;
      case akfilc_dds_RESET_LEARNING:
        cmd.kind = CommandKind::reset_learning;
        break;
      case akfilc_dds_RESET_FAULT:
        cmd.kind = CommandKind::reset_fault;
        break;
    }
    const daemon::CommandResult res = handler(cmd);
    // Every accepted command is logged; refusals as far as the throttle lets them.
    if (res.accepted || w.log.allow()) {
      spdlog::info("command {}{}{} from '{}' ({}): {}{}", dds::to_string(c.kind),
                   cmd.kind == CommandKind::start ? " " + std::to_string(cmd.trials) : "",
                   cmd.kind == CommandKind::start ? " trials" : "", sender, id,
                   res.accepted ? "accepted" : "REJECTED",
                   res.reason.empty() ? "" : ": " + res.reason);
    }
    reply(id, res.accepted, res.reason, res.accepted ? Outcome::accepted : Outcome::refused, true);
  }

  const daemon::DaemonConfig& cfg;
  const runtime::LoopStats& stats;
  CommandHandler handler;
  std::string version;
  dds::Participant participant;
  dds_entity_t w_state = 0, w_status = 0, w_loop = 0, w_trace = 0, w_reply = 0, r_command = 0;
  dds_entity_t waitset = 0, wake = 0, commands_ready = 0;

  mutable std::mutex mutex;  // queue, counters, replies: main and DDS threads only
  std::deque<Item> queue;
  bool stopping = false;
  ServiceCounters counters;
  std::map<std::string, std::pair<bool, std::string>> replies;
  std::deque<std::string> order;

  // DDS thread only
  StatsCopy last_trial_stats;
  akfilc_dds_LoopWindow last_window{};
  akfilc_dds_Lifecycle published_state = akfilc_dds_INIT;
  std::int64_t last_trial_index = -1;
  std::map<dds_instance_handle_t, Writer> writers;  ///< by remote command writer
  LogThrottle write_errors_logged{"failed DDS writes"};

  std::thread thread;
};

StatusService::StatusService(const daemon::DaemonConfig& config, const runtime::LoopStats& stats,
                             CommandHandler handler, std::string version)
    : impl_(std::make_unique<Impl>(config, stats, std::move(handler), std::move(version))) {}

StatusService::~StatusService() = default;

void StatusService::post_state(const StateSnapshot& s) {
  Impl::Item it;
  it.kind = Impl::Item::Kind::state;
  it.state = s;
  impl_->push(std::move(it));
}

void StatusService::post_trial(const daemon::TrialReport& r,
                               std::vector<daemon::Controller::Trace> traces) {
  Impl::Item it;
  it.kind = Impl::Item::Kind::trial;
  it.report = r;
  it.traces = std::move(traces);
  impl_->push(std::move(it));
}

ServiceCounters StatusService::counters() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->counters;
}

}  // namespace akfilc::ops

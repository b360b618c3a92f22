#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <utility>

#include <spdlog/spdlog.h>

#include "samples.hpp"
#include <akfilc/dds/domain.hpp>
#include <akfilc/estimation/predictor.hpp>
#include <akfilc/ops/status_service.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::ops {

namespace {

using Clock = std::chrono::steady_clock;
using samples::incoming;
using samples::set_seq;
using samples::StatsCopy;
using samples::to_dds;
using samples::window;

constexpr std::size_t kQueueMax = 256;
// Commands handled per round of the DDS thread, before the queued samples and the statistics get
// their turn: a flood must not hold back the status of the trials.
constexpr int kCommandsPerRound = 64;
// At exit the final samples are waited for (run()), at most kFinalAcks in all; after that a
// reliable writer with samples a reader has not acknowledged lingers WriterLingerDuration, 1 s
// each by Cyclone's default: a stopped or stuck monitor held the daemon's exit up for 3 s. The
// daemon's DDS configuration file may set it otherwise.
constexpr auto kFinalAcks = std::chrono::milliseconds(300);
constexpr const char* kDdsDefaults =
    R"(<CycloneDDS><Domain Id="any"><Internal><WriterLingerDuration>100ms</WriterLingerDuration>)"
    R"(</Internal></Domain></CycloneDDS>)";

}  // namespace

struct StatusService::Impl {
  Impl(const daemon::DaemonConfig& config, const runtime::LoopStats& s, CommandHandler h,
       std::string v)
      : cfg(config),
        stats(s),
        gate(config.machine_id, std::move(h)),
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
      gate.roll();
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
    gate.roll(Clock::now(), true);
    write_errors_logged.roll(Clock::now(), true);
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
    m.persist_failures = s.persist.failures;
    m.learning_unsaved = s.persist.unsaved;
    m.saved_next_trial = s.persist.on_disk_next_trial;
    m.persist_hold = s.persist.holding;
    m.persist_error = dds::dup(s.persist.last_error);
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
      m.wt_gain = a.wt_gain;
      m.wt_active = static_cast<std::uint32_t>(a.wt_active);
      m.wt_cut = a.wt_cut;
      m.wt_backoffs = static_cast<std::uint32_t>(a.wt_backoffs);
      m.wt_disabled = a.wt_disabled;
      m.state_saved = r.state_saved;
      m.persist_error = dds::dup(r.persist_error);
      static_assert(Predictor::kCandidates <= 8, "TrialStatus.predictor_scores holds 8");
      set_seq(m.predictor_scores, a.predictor_scores.data(), a.predictor_scores.size(), true);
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
      m.persist_failures = persist_failures;
    }
    count_written(dds_write(w_loop, &m), "the loop statistics");
    akfilc_dds_LoopStats_free(&m, DDS_FREE_CONTENTS);
  }

  /// Writes the gate's reply and counts it.
  void reply(const GateReply& r) {
    akfilc_dds_CommandReply m{};
    m.machine_id = dds::dup(cfg.machine_id);
    m.request_id = dds::dup(r.request_id);
    m.accepted = r.accepted;
    m.reason = dds::dup(r.reason);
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
    switch (r.outcome) {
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
    if (const auto r = gate.decide(incoming(c, writer))) {
      reply(*r);
    } else {
      count(&ServiceCounters::ignored);
    }
  }

  const daemon::DaemonConfig& cfg;
  const runtime::LoopStats& stats;
  CommandGate gate;  // DDS thread only
  std::string version;
  dds::Participant participant;
  dds_entity_t w_state = 0, w_status = 0, w_loop = 0, w_trace = 0, w_reply = 0, r_command = 0;
  dds_entity_t waitset = 0, wake = 0, commands_ready = 0;

  mutable std::mutex mutex;  // queue and counters: main and DDS threads
  std::deque<Item> queue;
  bool stopping = false;
  ServiceCounters counters;
  std::uint64_t persist_failures = 0;

  // DDS thread only
  StatsCopy last_trial_stats;
  akfilc_dds_LoopWindow last_window{};
  akfilc_dds_Lifecycle published_state = akfilc_dds_INIT;
  std::int64_t last_trial_index = -1;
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

void StatusService::count_persist_failure() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  ++impl_->persist_failures;
}

ServiceCounters StatusService::counters() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->counters;
}

}  // namespace akfilc::ops

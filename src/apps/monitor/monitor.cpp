#include "monitor.hpp"

#include <atomic>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <unistd.h>

#include "view.hpp"
#include <akfilc/dds/convergence_plot.hpp>
#include <akfilc/dds/json.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::apps::monitor {

namespace dds = akfilc::dds;

struct Monitor::Impl {
 public:
  Impl(const Options& o, dds_entity_t participant) : opt_(o), participant_(participant) {
    live_ = !o.json && !o.plain && isatty(STDOUT_FILENO) == 1;
    r_state_ = make_reader(dds::TopicKind::state);
    r_status_ = make_reader(dds::TopicKind::trial_status);
    r_loop_ = make_reader(dds::TopicKind::loop_stats);
    r_reply_ = make_reader(dds::TopicKind::command_reply);
    waitset_ = dds::check(dds_create_waitset(participant_), "waitset");
    guard_ = dds::check(dds_create_guardcondition(participant_), "guard condition");
    dds::check(dds_waitset_attach(waitset_, guard_, guard_), "attach");
    for (const dds_entity_t r : {r_state_, r_status_, r_loop_, r_reply_}) {
      const dds_entity_t rc = dds::check(dds_create_readcondition(r, DDS_ANY_STATE), "condition");
      dds::check(dds_waitset_attach(waitset_, rc, rc), "attach");
    }
  }

  /// Wakes run() from another thread (the signal thread).
  void interrupt() {
    stop_.store(true);
    dds_set_guardcondition(guard_, true);
  }

  int run() {
    const double t0 = steady_s();
    const double deadline = opt_.duration > 0 ? t0 + opt_.duration : -1.0;
    double next_draw = t0;
    if (live_) draw();
    while (!stop_.load() && !done_ && !broken_pipe_) {
      double wait_s = 1.0;
      if (deadline > 0) wait_s = std::min(wait_s, deadline - steady_s());
      if (live_ && dirty_) wait_s = std::min(wait_s, next_draw - steady_s());
      if (until_) wait_s = std::min(wait_s, until_->since_s + kUntilGrace - steady_s());
      if (wait_s > 0) {
        dds_attach_t triggered[8];
        dds_waitset_wait(waitset_, triggered, 8, static_cast<dds_duration_t>(wait_s * 1e9));
      }
      take_all();
      check_until();
      // Line by line for scripts; a failed flush is where a closed pipe shows (EPIPE).
      if (!live_ && std::fflush(stdout) != 0) broken_pipe_ = true;
      const double now = steady_s();
      // At most ten redraws a second, and one a second at least (the "heard ... ago" ages).
      if (live_ && ((dirty_ && now >= next_draw) || now >= next_draw + 1.0)) {
        draw();
        next_draw = now + 0.1;
      }
      if (deadline > 0 && now >= deadline) break;
    }
    if (live_) draw();
    std::fflush(stdout);
    write_plot();
    // The state reached counts even if its trial's status was still awaited at the end.
    // A reader that closed the pipe has what it wanted (`| head`): not an error.
    if (!done_ && !until_ && !stop_.load() && !broken_pipe_ &&
        (opt_.count > 0 || opt_.until_state)) {
      std::cerr << "akf-ilc-monitor: " << opt_.duration << " s passed before "
                << (opt_.until_state ? std::string("state ") + dds::to_string(*opt_.until_state)
                                     : std::to_string(opt_.count) + " trial statuses")
                << " (" << statuses_ << " trial statuses received)\n";
      return 1;
    }
    return 0;
  }

 private:
  dds_entity_t make_reader(dds::TopicKind t) {
    const dds_entity_t topic = dds::create_topic(participant_, t);
    dds_qos_t* q = dds::topic_qos(t);
    // A deeper history than the writer's keep-last 1: every trial's status must reach --json and
    // --plot even if this process is descheduled while two trials end (a reader's depth only
    // costs it memory; the writer never waits for it).
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
    const dds_entity_t r = dds_create_reader(participant_, topic, q, nullptr);
    dds_delete_qos(q);
    return dds::check(r, dds::topic_name(t));
  }

  /// --until-state is met once the state's machine has also published the status of the trial
  /// before the state's: the daemon reports a state at home (Finished, Paused, Stopped) as soon
  /// as the loop is there, while the learner may still be finishing that trial, whose status
  /// then follows a few milliseconds later; a script that stops at Finished wants the last
  /// trial's numbers. Nothing to wait for at trial 0, or when this machine has sent no status to
  /// this monitor (a daemon just started, resuming); at most kUntilGrace seconds in any case.
  void check_until() {
    if (!until_ || done_) return;
    const MachineView& m = machines_[until_->machine];
    bool have = true;
    for (const auto& [axis, a] : m.axes) have = have && a.trial >= until_->trial - 1;
    if (until_->trial <= 0 || have || steady_s() - until_->since_s >= kUntilGrace) done_ = true;
  }

  /// Whether a sample of `machine` is shown. (Once an exit condition is met the rest of the batch
  /// is not: --count N prints exactly N trial statuses.)
  bool wanted(const char* machine) const {
    return machine != nullptr && (opt_.machine.empty() || opt_.machine == machine);
  }

  void out(const std::string& line) {
    if (broken_pipe_) return;
    if (std::fwrite(line.data(), 1, line.size(), stdout) != line.size() ||
        std::fputc('\n', stdout) == EOF) {
      // The reader went (e.g. `| head`): stop, still writing the plot.
      broken_pipe_ = true;
    }
  }

  /// Takes every sample of `reader`; `f(sample, info)` for the valid ones, `gone(key, info)` for
  /// instances whose writer went or that were disposed.
  template <typename T, typename F, typename G>
  void take(dds_entity_t reader, const dds_topic_descriptor_t* desc, F f, G gone) {
    constexpr int kMax = 32;
    void* samples[kMax] = {};
    dds_sample_info_t infos[kMax];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, kMax, kMax);
      if (n <= 0) return;
      const std::int64_t received = akfilc::runtime::realtime_ns();
      for (int i = 0; i < n; ++i) {
        if (infos[i].valid_data) {
          f(*static_cast<const T*>(samples[i]), received);
        } else if (infos[i].instance_state != DDS_IST_ALIVE) {
          T key{};
          if (dds_instance_get_key(reader, infos[i].instance_handle, &key) == DDS_RETCODE_OK) {
            gone(key, infos[i].instance_state == DDS_IST_NOT_ALIVE_DISPOSED, received);
            dds_sample_free(&key, desc, DDS_FREE_CONTENTS);
          }
        }
      }
      // Cyclone marks a sample still unread when its instance stops being alive with that state
      // instead of adding an invalid sample (a daemon's last state, taken after it exited): each
      // such instance's end once, after its samples.
      for (int i = n - 1; i >= 0; --i) {
        if (!infos[i].valid_data || infos[i].instance_state == DDS_IST_ALIVE) continue;
        bool later = false;
        for (int k = i + 1; k < n; ++k)
          later = later || infos[k].instance_handle == infos[i].instance_handle;
        if (!later)
          gone(*static_cast<const T*>(samples[i]),
               infos[i].instance_state == DDS_IST_NOT_ALIVE_DISPOSED, received);
      }
      dds_return_loan(reader, samples, n);
      if (n < kMax) return;
    }
  }

  void take_all() {
    take<akfilc_dds_ControllerState>(
        r_state_, &akfilc_dds_ControllerState_desc,
        [&](const auto& s, std::int64_t rx) { on_state(s, rx); },
        [&](const auto& k, bool disposed, std::int64_t rx) {
          if (done_ || !wanted(k.machine_id)) return;
          machines_[k.machine_id].alive = false;
          dirty_ = true;
          if (opt_.json) {
            out(dds::instance_gone_json(dds::topic_name(dds::TopicKind::state), k.machine_id, "",
                                        disposed, rx));
          } else if (!live_) {
            out(clock_text(rx) + " " + k.machine_id + " gone (its daemon's writer left)");
          }
        });
    take<akfilc_dds_TrialStatus>(
        r_status_, &akfilc_dds_TrialStatus_desc,
        [&](const auto& s, std::int64_t rx) { on_status(s, rx); },
        [](const auto&, bool, std::int64_t) {});
    take<akfilc_dds_LoopStats>(
        r_loop_, &akfilc_dds_LoopStats_desc,
        [&](const auto& s, std::int64_t rx) { on_loop(s, rx); },
        [](const auto&, bool, std::int64_t) {});
    take<akfilc_dds_CommandReply>(
        r_reply_, &akfilc_dds_CommandReply_desc,
        [&](const auto& s, std::int64_t rx) { on_reply(s, rx); },
        [](const auto&, bool, std::int64_t) {});
  }

  /// The view of the sample's machine, or null when the monitor is done or not after it.
  MachineView* machine(const char* machine_id) {
    if (done_ || !wanted(machine_id)) return nullptr;
    return &machines_[machine_id];
  }

  void on_state(const akfilc_dds_ControllerState& s, std::int64_t rx) {
    MachineView* const m = machine(s.machine_id);
    if (m == nullptr) return;
    const StateView v{.state = s.state,
                      .trial = s.trial,
                      .planned = s.trials_planned,
                      .paused = s.paused,
                      .fault = str(s.fault),
                      .fault_axis = s.fault_axis,
                      .emcy = s.emcy_code,
                      .fault_value = s.fault_value,
                      .hash = s.config_hash,
                      .version = str(s.version),
                      .unsaved = s.learning_unsaved,
                      .persist_hold = s.persist_hold,
                      .saved_next_trial = s.saved_next_trial,
                      .persist_failures = s.persist_failures,
                      .persist_error = str(s.persist_error)};
    m->state = v;
    m->alive = true;
    m->heard_s = steady_s();
    dirty_ = true;
    if (opt_.json) {
      out(dds::to_json(s, rx));
    } else if (!live_) {
      out(clock_text(rx) + " " + s.machine_id + " state " + dds::to_string(s.state) + " trial " +
          std::to_string(s.trial) + " " + planned_text(v) + (s.paused ? " paused" : "") +
          (v.fault.empty() ? "" : " FAULT " + fault_text(v)) +
          (v.unsaved ? " " + unsaved_text(v) : ""));
    }
    if (opt_.until_state && s.state == *opt_.until_state && !until_)
      until_ = UntilState{s.machine_id, s.trial, steady_s()};
  }

  void on_status(const akfilc_dds_TrialStatus& s, std::int64_t rx) {
    MachineView* const m = machine(s.machine_id);
    if (m == nullptr) return;
    const AxisView a{.trial = s.trial,
                     .learned = s.learned,
                     .mae = s.mae,
                     .rms = s.rms,
                     .max_error = s.max_error,
                     .contraction = s.contraction,
                     .solve_ms = s.solve_ms,
                     .theta = values(s.theta),
                     .theta_std = values(s.theta_std),
                     .predictor = str(s.predictor),
                     .saturations = s.saturations,
                     .rejected = s.rejected_samples,
                     .trial_end_ns = s.trial_end_ns,
                     .received_ns = rx};
    m->axes[str(s.axis)] = a;
    m->heard_s = steady_s();
    dirty_ = true;
    plot_.add(s.machine_id, str(s.axis), s.trial, s.mae);
    ++statuses_;
    if (opt_.json) {
      out(dds::to_json(s, rx));
    } else if (!live_) {
      out(clock_text(rx) + " " + s.machine_id + " " + str(s.axis) + " trial " +
          std::to_string(s.trial) + " MAE " + fmt("%.3e", s.mae) + " RMS " + fmt("%.3e", s.rms) +
          " max " + fmt("%.3e", s.max_error) + (s.learned ? "" : " (not learned)") + " " +
          a.predictor + " contraction " + fmt("%.3f", s.contraction) + " solve " +
          fmt("%.3f", s.solve_ms) + " ms saturations " + std::to_string(s.saturations) +
          " rejected " + std::to_string(s.rejected_samples) + " theta " + theta_text(a) +
          (s.wt_gain > 0.0 || s.wt_backoffs > 0
               ? " within-trial gain " + fmt("%.3f", s.wt_gain) + " halvings " +
                     std::to_string(s.wt_backoffs) + (s.wt_cut ? " (cut)" : "") +
                     (s.wt_disabled ? " (off)" : "")
               : std::string()));
    }
    if (opt_.count > 0 && statuses_ >= opt_.count) done_ = true;
  }

  void on_loop(const akfilc_dds_LoopStats& s, std::int64_t rx) {
    MachineView* const m = machine(s.machine_id);
    if (m == nullptr) return;
    m->loop = s;
    m->loop->machine_id = nullptr;  // the loan's string is not ours to keep
    m->heard_s = steady_s();
    dirty_ = true;
    if (opt_.json) {
      out(dds::to_json(s, rx));
    } else if (!live_) {
      out(clock_text(rx) + " " + s.machine_id + " loop since start: " + window_text(s.since_start) +
          " | trial " + std::to_string(s.trial) + ": " + window_text(s.last_trial) + " | DDS " +
          service_text(s.service) +
          (s.persist_failures > 0 ? " | PERSIST FAILURES " + std::to_string(s.persist_failures)
                                  : ""));
    }
  }

  void on_reply(const akfilc_dds_CommandReply& s, std::int64_t rx) {
    MachineView* const m = machine(s.machine_id);
    if (m == nullptr) return;
    m->reply = ReplyView{str(s.request_id), str(s.reason), s.accepted, s.state};
    dirty_ = true;
    if (opt_.json) {
      out(dds::to_json(s, rx));
    } else if (!live_) {
      out(clock_text(rx) + " " + s.machine_id + " command " + str(s.request_id) + " " +
          (s.accepted ? "accepted" : "REJECTED") + ": " + str(s.reason));
    }
  }

  void draw() {
    dirty_ = false;
    std::ostringstream o;
    const double now = steady_s();
    o << "akf-ilc-monitor   domain " << opt_.domain << "   "
      << (opt_.machine.empty() ? "all machines" : "machine " + opt_.machine) << "   "
      << clock_text(akfilc::runtime::realtime_ns()) << "   (Ctrl-C to quit)\n\n";
    if (machines_.empty()) o << "waiting for akf-ilcd on domain " << opt_.domain << " ...\n";
    for (const auto& [id, m] : machines_) {
      o << id;
      if (m.state) {
        const StateView& s = *m.state;
        o << "   " << dds::to_string(s.state) << "   trial " << s.trial << " " << planned_text(s)
          << "   paused " << (s.paused ? "yes" : "no") << "   fault " << fault_text(s) << "\n"
          << "  akf-ilcd " << s.version << "   config hash ";
        char h[24];
        std::snprintf(h, sizeof h, "0x%016llx", s.hash);
        o << h;
        if (s.unsaved) o << "\n  " << unsaved_text(s);
      }
      o << "   heard " << fmt("%.1f", now - m.heard_s) << " s ago"
        << (m.alive ? "" : "   DAEMON GONE (its writer left)") << "\n";
      if (!m.axes.empty()) {
        char line[256];
        std::snprintf(line, sizeof line, "  %-6s %6s %-7s %10s %10s %10s %7s %8s %5s %5s  %s\n",
                      "axis", "trial", "learned", "MAE [m]", "RMS [m]", "max [m]", "contr.",
                      "solve ms", "sat", "rej", "predictor");
        o << line;
        for (const auto& [axis, a] : m.axes) {
          std::snprintf(
              line, sizeof line, "  %-6s %6lld %-7s %10s %10s %10s %7s %8s %5lu %5lu  %s\n",
              axis.c_str(), static_cast<long long>(a.trial), a.learned ? "yes" : "no",
              fmt("%.3e", a.mae).c_str(), fmt("%.3e", a.rms).c_str(),
              fmt("%.3e", a.max_error).c_str(), fmt("%.3f", a.contraction).c_str(),
              fmt("%.3f", a.solve_ms).c_str(), a.saturations, a.rejected, a.predictor.c_str());
          o << line;
        }
        for (const auto& [axis, a] : m.axes)
          o << "  " << axis << " theta " << theta_text(a) << "\n";
      }
      if (m.loop) {
        o << "  loop since start:  " << window_text(m.loop->since_start) << "\n"
          << "  loop trial " << m.loop->trial << ":  " << window_text(m.loop->last_trial) << "\n"
          << "  DDS " << service_text(m.loop->service) << "\n";
        if (m.loop->persist_failures > 0)
          o << "  PERSISTING THE LEARNED STATE FAILED " << m.loop->persist_failures << " times\n";
      }
      if (m.reply) {
        o << "  last command " << m.reply->request_id << ": "
          << (m.reply->accepted ? "accepted" : "REJECTED") << ": " << m.reply->reason << "\n";
      }
      o << "\n";
    }
    // Home, then every line cleared to its end and the rest of the screen: no flicker.
    std::string text = "\x1b[H";
    std::istringstream lines(o.str());
    for (std::string l; std::getline(lines, l);) text += l + "\x1b[K\n";
    text += "\x1b[J";
    if (std::fwrite(text.data(), 1, text.size(), stdout) != text.size() || std::fflush(stdout) != 0)
      broken_pipe_ = true;
  }

  void write_plot() {
    if (opt_.plot.empty()) return;
    std::ofstream f(opt_.plot, std::ios::trunc);
    f << dds::convergence_svg(plot_.series(),
                              "Convergence: MAE per trial (" + std::to_string(plot_.points()) +
                                  " trial statuses, domain " + std::to_string(opt_.domain) + ")");
    if (!f) std::cerr << "akf-ilc-monitor: cannot write the plot " << opt_.plot << "\n";
  }

  const Options& opt_;
  dds_entity_t participant_;
  dds_entity_t r_state_ = 0, r_status_ = 0, r_loop_ = 0, r_reply_ = 0, waitset_ = 0, guard_ = 0;
  bool live_ = false;
  bool dirty_ = false;
  bool done_ = false;
  bool broken_pipe_ = false;
  std::atomic<bool> stop_{false};
  long statuses_ = 0;
  std::map<std::string, MachineView> machines_;
  dds::ConvergenceLog plot_;
  struct UntilState {
    std::string machine;
    std::int64_t trial = 0;
    double since_s = 0.0;
  };
  static constexpr double kUntilGrace = 2.0;
  std::optional<UntilState> until_;  ///< --until-state seen, waiting for its trial's status
};

Monitor::Monitor(const Options& o, dds_entity_t participant)
    : impl_(std::make_unique<Impl>(o, participant)) {}

Monitor::~Monitor() = default;

void Monitor::interrupt() {
  impl_->interrupt();
}

int Monitor::run() {
  return impl_->run();
}

}  // namespace akfilc::apps::monitor

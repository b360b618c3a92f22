// akf-ilc-monitor: watches akf-ilcd daemons over DDS (akfilc/state, trial_status, loop_stats and
// command_reply; src/dds/akfilc.idl). See kUsage below and README.md ("DDS topics").
//
// On a terminal it redraws a live view (ANSI clear and redraw, no curses); otherwise it prints one
// plain line per sample, or with --json one JSON object per sample (include/akfilc/dds/json.hpp).
// Late joiners get the current picture at once: the state, trial status and loop statistics are
// transient-local, so the last sample of every machine (and axis) arrives on discovery.

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <getopt.h>
#include <iostream>
#include <map>
#include <optional>
#include <signal.h>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "cli.hpp"
#include <akfilc/dds/convergence_plot.hpp>
#include <akfilc/dds/domain.hpp>
#include <akfilc/dds/json.hpp>
#include <akfilc/runtime/realtime.hpp>

namespace dds = akfilc::dds;

namespace {

constexpr const char* kUsage =
    "usage: akf-ilc-monitor [--domain N] [--dds-config FILE] [--machine ID] [--json | --plain]\n"
    "                       [--plot FILE] [--duration S] [--count N] [--until-state STATE]\n"
    "  --domain N          DDS domain id (default 0; akf-ilcd's dds.domain_id)\n"
    "  --dds-config FILE   Cyclone DDS XML configuration (default: Cyclone's defaults, which\n"
    "                      honour CYCLONEDDS_URI); use akf-ilcd's dds.config to be sure to meet "
    "it\n"
    "  --machine ID        only this machine (default: every machine on the domain)\n"
    "  --json              one JSON object per received sample and line: the IDL's fields plus\n"
    "                      \"topic\" and \"received_ns\" (CLOCK_REALTIME at receipt)\n"
    "  --plain             one line per sample even on a terminal (the default elsewhere)\n"
    "  --plot FILE         at exit, write the convergence chart (MAE per trial, log scale) as SVG\n"
    "  --duration S        exit after S seconds\n"
    "  --count N           exit after N trial statuses (one per machine, axis and trial)\n"
    "  --until-state STATE exit when a machine reports STATE (e.g. Finished, Paused, Stopped)\n"
    "  --help              this text\n"
    "Exit status: 0 done or ended by SIGINT/SIGTERM; 1 --duration ran out before --count or\n"
    "--until-state was met, or a runtime error; 2 bad command line or DDS configuration.\n";

[[noreturn]] void usage_error(const std::string& what) {
  akfilc::apps::usage_exit("akf-ilc-monitor", what, kUsage);
}

double steady_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string str(const char* s) {
  return s != nullptr ? std::string(s) : std::string();
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

constexpr akfilc_dds_Lifecycle kStates[] = {
    akfilc_dds_INIT,    akfilc_dds_CONNECTING, akfilc_dds_IDLE,     akfilc_dds_HOMING,
    akfilc_dds_RUNNING, akfilc_dds_LEARNING,   akfilc_dds_FINISHED, akfilc_dds_FAULT,
    akfilc_dds_STOPPED, akfilc_dds_PAUSED};

std::optional<akfilc_dds_Lifecycle> state_from_string(const std::string& s) {
  for (const auto st : kStates) {
    if (lower(dds::to_string(st)) == lower(s)) return st;
  }
  return std::nullopt;
}

// -- what the live view shows, copied out of the DDS samples --

struct StateView {
  akfilc_dds_Lifecycle state = akfilc_dds_INIT;
  std::int64_t trial = 0, planned = -1;
  bool paused = false;
  std::string fault;
  int fault_axis = -1;
  unsigned emcy = 0;
  double fault_value = 0.0;
  unsigned long long hash = 0;
  std::string version;
};

struct AxisView {
  std::int64_t trial = 0;
  bool learned = true;
  double mae = 0, rms = 0, max_error = 0, contraction = 0, solve_ms = 0;
  std::vector<double> theta, theta_std;
  std::string predictor;
  unsigned long saturations = 0, rejected = 0;
  std::int64_t trial_end_ns = 0, received_ns = 0;
};

struct ReplyView {
  std::string request_id, reason;
  bool accepted = false;
  akfilc_dds_Lifecycle state = akfilc_dds_INIT;
};

struct MachineView {
  std::optional<StateView> state;
  bool alive = true;  // false: its state writer went (the daemon exited)
  std::map<std::string, AxisView> axes;
  std::optional<akfilc_dds_LoopStats> loop;  // plain data: no strings kept but the key
  std::optional<ReplyView> reply;
  double heard_s = 0.0;  // steady clock of the last sample
};

std::string fmt(const char* f, double v) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string clock_text(std::int64_t ns) {
  const std::time_t t = static_cast<std::time_t>(ns / 1000000000LL);
  std::tm tm{};
  localtime_r(&t, &tm);
  char b[32];
  std::snprintf(b, sizeof b, "%02d:%02d:%02d.%03d", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>((ns / 1000000) % 1000));
  return b;
}

std::string fault_text(const StateView& s) {
  if (s.fault.empty()) return "none";
  std::string f = s.fault;
  if (s.fault_axis >= 0) f += " on axis #" + std::to_string(s.fault_axis);
  if (s.emcy != 0) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%04X", s.emcy);
    f += std::string(" EMCY ") + b;
  }
  if (s.fault_value != 0.0) f += " value " + fmt("%.4g", s.fault_value);
  return f;
}

std::string planned_text(const StateView& s) {
  return s.planned < 0 ? std::string("(until stopped)") : "of " + std::to_string(s.planned);
}

std::string theta_text(const AxisView& a) {
  std::string t;
  for (std::size_t i = 0; i < a.theta.size(); ++i) {
    if (i > 0) t += "  ";
    t += fmt("%.6g", a.theta[i]);
    if (i < a.theta_std.size()) t += " ±" + fmt("%.2g", a.theta_std[i]);
  }
  return t.empty() ? std::string("-") : t;
}

std::string window_text(const akfilc_dds_LoopWindow& w) {
  std::ostringstream o;
  o << "wake-up p50/p99/max " << fmt("%.0f", w.wakeup_p50_us) << "/" << fmt("%.0f", w.wakeup_p99_us)
    << "/" << fmt("%.0f", w.wakeup_max_us) << " us  exec avg/max " << fmt("%.1f", w.exec_avg_us)
    << "/" << fmt("%.1f", w.exec_max_us) << " us  overruns " << w.overruns << "  missing "
    << w.missing_feedback << "  cycles " << w.cycles;
  return o.str();
}

std::string service_text(const akfilc_dds_ServiceCounters& c) {
  std::ostringstream o;
  o << "commands " << c.commands << " (accepted " << c.accepted << ", invalid "
    << c.rejected_invalid << ", refused " << c.rejected_refused << ", rate-limited "
    << c.rate_limited << ", duplicates " << c.duplicates << "), other machines' " << c.ignored
    << "  samples written " << c.samples_written << ", dropped " << c.samples_dropped
    << ", write errors " << c.write_errors;
  return o.str();
}

struct Options {
  int domain = 0;
  std::string dds_config;
  std::string machine;
  bool json = false;
  bool plain = false;
  std::string plot;
  double duration = -1.0;
  long count = -1;
  std::optional<akfilc_dds_Lifecycle> until_state;
};

Options parse(int argc, char** argv) {
  enum : int {
    kDomain = 1000,
    kConfig,
    kMachine,
    kJson,
    kPlain,
    kPlot,
    kDuration,
    kCount,
    kUntil,
    kHelp
  };
  static const option options[] = {{"domain", required_argument, nullptr, kDomain},
                                   {"dds-config", required_argument, nullptr, kConfig},
                                   {"machine", required_argument, nullptr, kMachine},
                                   {"json", no_argument, nullptr, kJson},
                                   {"plain", no_argument, nullptr, kPlain},
                                   {"plot", required_argument, nullptr, kPlot},
                                   {"duration", required_argument, nullptr, kDuration},
                                   {"count", required_argument, nullptr, kCount},
                                   {"until-state", required_argument, nullptr, kUntil},
                                   {"help", no_argument, nullptr, kHelp},
                                   {nullptr, 0, nullptr, 0}};
  Options o;
  opterr = 0;
  int c = 0;
  while ((c = getopt_long(argc, argv, "", options, nullptr)) != -1) {
    char* end = nullptr;
    switch (c) {
      case kDomain: {
        const long v = std::strtol(optarg, &end, 10);
        if (end == optarg || *end != '\0' || v < 0 || v > 232)
          usage_error(std::string("--domain: expected 0..232, got '") + optarg + "'");
        o.domain = static_cast<int>(v);
        break;
      }
      case kConfig:
        o.dds_config = optarg;
        break;
      case kMachine:
        o.machine = optarg;
        if (o.machine.empty()) usage_error("--machine: expected a machine id");
        break;
      case kJson:
        o.json = true;
        break;
      case kPlain:
        o.plain = true;
        break;
      case kPlot:
        o.plot = optarg;
        break;
      case kDuration: {
        o.duration = std::strtod(optarg, &end);
        if (end == optarg || *end != '\0' || !(o.duration > 0 && o.duration < 1e9))
          usage_error(std::string("--duration: expected seconds > 0, got '") + optarg + "'");
        break;
      }
      case kCount: {
        o.count = std::strtol(optarg, &end, 10);
        if (end == optarg || *end != '\0' || o.count <= 0)
          usage_error(std::string("--count: expected a whole number > 0, got '") + optarg + "'");
        break;
      }
      case kUntil: {
        o.until_state = state_from_string(optarg);
        if (!o.until_state) {
          std::string names;
          for (const auto s : kStates)
            names += std::string(names.empty() ? "" : ", ") + dds::to_string(s);
          usage_error(std::string("--until-state: unknown state '") + optarg + "' (one of " +
                      names + ")");
        }
        break;
      }
      case kHelp:
        std::cout << kUsage;
        std::exit(0);
      default:
        usage_error(std::string("unknown or incomplete option '") + argv[optind - 1] + "'");
    }
  }
  if (optind < argc) usage_error(std::string("unexpected argument '") + argv[optind] + "'");
  if (o.json && o.plain) usage_error("--json and --plain exclude each other");
  return o;
}

class Monitor {
 public:
  Monitor(const Options& o, dds_entity_t participant) : opt_(o), participant_(participant) {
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

  void on_state(const akfilc_dds_ControllerState& s, std::int64_t rx) {
    if (done_ || !wanted(s.machine_id)) return;
    MachineView& m = machines_[s.machine_id];
    StateView v;
    v.state = s.state;
    v.trial = s.trial;
    v.planned = s.trials_planned;
    v.paused = s.paused;
    v.fault = str(s.fault);
    v.fault_axis = s.fault_axis;
    v.emcy = s.emcy_code;
    v.fault_value = s.fault_value;
    v.hash = s.config_hash;
    v.version = str(s.version);
    m.state = v;
    m.alive = true;
    m.heard_s = steady_s();
    dirty_ = true;
    if (opt_.json) {
      out(dds::to_json(s, rx));
    } else if (!live_) {
      out(clock_text(rx) + " " + s.machine_id + " state " + dds::to_string(s.state) + " trial " +
          std::to_string(s.trial) + " " + planned_text(v) + (s.paused ? " paused" : "") +
          (v.fault.empty() ? "" : " FAULT " + fault_text(v)));
    }
    if (opt_.until_state && s.state == *opt_.until_state && !until_)
      until_ = UntilState{s.machine_id, s.trial, steady_s()};
  }

  void on_status(const akfilc_dds_TrialStatus& s, std::int64_t rx) {
    if (done_ || !wanted(s.machine_id)) return;
    MachineView& m = machines_[s.machine_id];
    AxisView a;
    a.trial = s.trial;
    a.learned = s.learned;
    a.mae = s.mae;
    a.rms = s.rms;
    a.max_error = s.max_error;
    a.theta.assign(s.theta._buffer, s.theta._buffer + s.theta._length);
    a.theta_std.assign(s.theta_std._buffer, s.theta_std._buffer + s.theta_std._length);
    a.predictor = str(s.predictor);
    a.contraction = s.contraction;
    a.solve_ms = s.solve_ms;
    a.saturations = s.saturations;
    a.rejected = s.rejected_samples;
    a.trial_end_ns = s.trial_end_ns;
    a.received_ns = rx;
    m.axes[str(s.axis)] = a;
    m.heard_s = steady_s();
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
          " rejected " + std::to_string(s.rejected_samples) + " theta " + theta_text(a));
    }
    if (opt_.count > 0 && statuses_ >= opt_.count) done_ = true;
  }

  void on_loop(const akfilc_dds_LoopStats& s, std::int64_t rx) {
    if (done_ || !wanted(s.machine_id)) return;
    MachineView& m = machines_[s.machine_id];
    m.loop = s;
    m.loop->machine_id = nullptr;  // the loan's string is not ours to keep
    m.heard_s = steady_s();
    dirty_ = true;
    if (opt_.json) {
      out(dds::to_json(s, rx));
    } else if (!live_) {
      out(clock_text(rx) + " " + s.machine_id + " loop since start: " + window_text(s.since_start) +
          " | trial " + std::to_string(s.trial) + ": " + window_text(s.last_trial) + " | DDS " +
          service_text(s.service));
    }
  }

  void on_reply(const akfilc_dds_CommandReply& s, std::int64_t rx) {
    if (done_ || !wanted(s.machine_id)) return;
    MachineView& m = machines_[s.machine_id];
    m.reply = ReplyView{str(s.request_id), str(s.reason), s.accepted, s.state};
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

}  // namespace

int main(int argc, char** argv) {
  const Options opt = parse(argc, argv);

  // SIGINT/SIGTERM are taken by one thread (sigtimedwait), which wakes the waitset: every thread,
  // Cyclone's included, inherits the blocked mask, so none is interrupted in a DDS call. A reader
  // that closes the pipe must not kill us before the plot is written: EPIPE ends the run instead.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  int rc = 0;
  try {
    dds::Participant participant(opt.domain, opt.dds_config);
    Monitor monitor(opt, participant.get());
    std::atomic<bool> finished{false};
    std::thread waiter([&] {
      const timespec tick{0, 100000000};
      while (!finished.load()) {
        siginfo_t info{};
        if (sigtimedwait(&signals, &info, &tick) > 0) monitor.interrupt();
      }
    });
    // For scripts (and tests) that must not start the daemon before the readers exist.
    std::cerr << "akf-ilc-monitor: listening on domain " << opt.domain
              << (opt.dds_config.empty() ? "" : " (" + opt.dds_config + ")") << "\n";
    rc = monitor.run();
    finished = true;
    waiter.join();
  } catch (const dds::DdsError& e) {
    std::cerr << "akf-ilc-monitor: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "akf-ilc-monitor: " << e.what() << "\n";
    return 1;
  }
  return rc;
}

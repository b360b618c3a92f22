// akf-ilcd: the AKF-ILC motion-controller daemon. See README.md and docs/configuration.md.
//
//   akf-ilcd [CONFIG.yaml] [--check-config] [--trials N] [--state-dir DIR] [--reset-learning]
//            [--out DIR]
//
// Exit status: 0 finished or stopped by SIGTERM/SIGINT; 2 bad configuration, command line or
// refused state file; 3 stopped in Fault; 1 anything else.

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <getopt.h>
#include <iomanip>
#include <iostream>
#include <memory>
#include <signal.h>
#include <sstream>
#include <sys/resource.h>
#include <thread>
#include <unistd.h>

#include <spdlog/async.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include "cli.hpp"
#include <akfilc/can/in_memory_bus.hpp>
#include <akfilc/can/socketcan_bus.hpp>
#include <akfilc/config/yaml_reader.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>
#include <akfilc/dds/domain.hpp>
#include <akfilc/drive/drive_sim.hpp>
#include <akfilc/ops/status_service.hpp>
#include <akfilc/service/notifier.hpp>
#include <akfilc/service/status.hpp>

#ifndef AKFILC_DEFAULT_CONFIG
#define AKFILC_DEFAULT_CONFIG "/etc/akf-ilc/akf-ilcd.yaml"
#endif

namespace fs = std::filesystem;
using namespace akfilc;

namespace {

constexpr const char* kUsage =
    "usage: akf-ilcd [CONFIG.yaml] [--check-config] [--trials N] [--state-dir DIR]\n"
    "                [--reset-learning] [--out DIR]\n"
    "  --check-config    validate the configuration and exit (0 valid, 2 not)\n"
    "  --trials N        number of trials (0: until stopped), overrides trial.trials\n"
    "  --state-dir DIR   where the learned state lives, overrides state_dir\n"
    "  --reset-learning  start fresh; an existing state file is kept aside, not deleted\n"
    "  --out DIR         write trials.csv and traces.csv (for tools/plot-experiment) there\n";

[[noreturn]] void usage_error(const std::string& what) {
  apps::usage_exit("akf-ilcd", what, kUsage);
}

std::shared_ptr<spdlog::logger> make_logger(const std::string& level) {
  spdlog::init_thread_pool(8192, 1);
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto log = std::make_shared<spdlog::async_logger>("akf-ilcd", sink, spdlog::thread_pool(),
                                                    spdlog::async_overflow_policy::overrun_oldest);
  // journald stamps each line itself; on a terminal the time is worth having.
  log->set_pattern(std::getenv("JOURNAL_STREAM") != nullptr ? "%l: %v" : "%H:%M:%S.%e %l: %v");
  log->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(log);
  return log;
}

std::string fmt_mae(const daemon::TrialReport& r, const daemon::DaemonConfig& c) {
  std::ostringstream s;
  for (std::size_t j = 0; j < r.mae.size(); ++j) {
    s << "  " << c.axes[j].name << " " << std::scientific << std::setprecision(2) << r.mae[j];
  }
  return s.str();
}

void log_event(const daemon::Event& e, const daemon::DaemonConfig& c) {
  using T = daemon::Event::Type;
  switch (e.type) {
    case T::state:
      // Every trial passes Homing, Running and Learning: those are debug detail; the rest is news.
      if (e.state == daemon::Lifecycle::homing || e.state == daemon::Lifecycle::running ||
          e.state == daemon::Lifecycle::learning) {
        spdlog::debug("state {} (trial {})", daemon::to_string(e.state), e.trial);
      } else {
        spdlog::info("state {} (trial {})", daemon::to_string(e.state), e.trial);
      }
      break;
    case T::fault: {
      const std::string axis = e.axis >= 0 && static_cast<std::size_t>(e.axis) < c.axes.size()
                                   ? " on axis " + c.axes[static_cast<std::size_t>(e.axis)].name
                                   : "";
      if (e.reason == daemon::FaultReason::emcy) {
        spdlog::error(
            "FAULT in trial {}: {}{} (error code 0x{:04X}); drives quick-stopped and disabled",
            e.trial, daemon::to_string(e.reason), axis, e.code);
      } else if (e.reason == daemon::FaultReason::heartbeat_lost) {
        spdlog::error(
            "FAULT in trial {}: {}{} (none for {:.3f} s, timeout {} s); drives quick-stopped and "
            "disabled",
            e.trial, daemon::to_string(e.reason), axis, e.value, c.bus.heartbeat_timeout);
      } else if (e.reason == daemon::FaultReason::following_error) {
        spdlog::error("FAULT in trial {}: {}{} ({:.4f} m); drives quick-stopped and disabled",
                      e.trial, daemon::to_string(e.reason), axis, e.value);
      } else {
        spdlog::error("FAULT in trial {}: {}{}; drives quick-stopped and disabled", e.trial,
                      daemon::to_string(e.reason), axis);
      }
      break;
    }
    case T::realtime:
      if (e.rt.fifo) {
        spdlog::info("loop thread: SCHED_FIFO priority {}", c.realtime.priority);
      } else if (c.realtime.priority > 0) {
        spdlog::warn(
            "loop thread: SCHED_FIFO priority {} REFUSED ({}): it runs as an ordinary thread and "
            "its "
            "timing is not guaranteed (grant CAP_SYS_NICE or LimitRTPRIO)",
            c.realtime.priority, std::strerror(e.rt.fifo_errno));
      }
      if (c.realtime.lock_memory && !e.rt.memory_locked) {
        spdlog::warn("mlockall refused ({}): memory may be paged out",
                     std::strerror(e.rt.mlock_errno));
      }
      if (c.realtime.cpu >= 0 && !e.rt.pinned) {
        spdlog::warn("CPU affinity {} refused ({})", c.realtime.cpu,
                     std::strerror(e.rt.affinity_errno));
      }
      break;
    case T::learning_late:
      spdlog::warn("learning is late for trial {}: the axes wait at home", e.trial);
      break;
    case T::trial_rejected:
      spdlog::warn("trial {} had too many missing or rejected samples: not learned from", e.trial);
      break;
    case T::learning_reset:
      spdlog::warn("learning reset: nominal models, trial 0; waiting for a start command");
      break;
    case T::fault_cleared:
      spdlog::warn(
          "fault reset by command ({}): bringing the drives up again; trial {} runs again "
          "from its start",
          daemon::to_string(e.reason), e.trial);
      break;
  }
}

}  // namespace

int main(int argc, char** argv) {
  enum : int { kCheck = 1000, kTrials, kStateDir, kReset, kOut, kHelp };
  static const option options[] = {{"check-config", no_argument, nullptr, kCheck},
                                   {"trials", required_argument, nullptr, kTrials},
                                   {"state-dir", required_argument, nullptr, kStateDir},
                                   {"reset-learning", no_argument, nullptr, kReset},
                                   {"out", required_argument, nullptr, kOut},
                                   {"help", no_argument, nullptr, kHelp},
                                   {nullptr, 0, nullptr, 0}};
  bool check_only = false;
  bool reset = false;
  long trials = -1;
  std::string state_dir;
  std::string out_dir;
  opterr = 0;
  int c = 0;
  while ((c = getopt_long(argc, argv, "", options, nullptr)) != -1) {
    switch (c) {
      case kCheck:
        check_only = true;
        break;
      case kTrials: {
        char* end = nullptr;
        trials = std::strtol(optarg, &end, 10);
        if (end == optarg || *end != '\0' || trials < 0 || trials > 100000000) {
          usage_error(std::string("--trials: expected a whole number >= 0, got '") + optarg + "'");
        }
        break;
      }
      case kStateDir:
        state_dir = optarg;
        break;
      case kReset:
        reset = true;
        break;
      case kOut:
        out_dir = optarg;
        break;
      case kHelp:
        std::cout << kUsage;
        return 0;
      default:
        usage_error(std::string("unknown or incomplete option '") + argv[optind - 1] + "'");
    }
  }
  if (argc - optind > 1) usage_error("expected at most one configuration file");
  const std::string path = optind < argc ? argv[optind] : AKFILC_DEFAULT_CONFIG;

  daemon::DaemonConfig cfg;
  try {
    cfg = daemon::load_daemon_config(path);
  } catch (const ConfigError& e) {
    std::cerr << "akf-ilcd: " << e.what() << "\n";
    return 2;
  } catch (const ReferenceError& e) {
    std::cerr << "akf-ilcd: " << e.what() << "\n";
    return 2;
  }
  if (trials >= 0) cfg.trial.trials = static_cast<int>(trials);
  if (!state_dir.empty()) cfg.state_dir = state_dir;
  const daemon::GainLifetime life = daemon::simulated_gain_lifetime(cfg);
  if (trials > 0 && life.trial >= 0 && trials > life.trial) {
    // As the loader refuses trial.trials beyond the simulated tool's life.
    usage_error("--trials " + std::to_string(trials) + ": the simulated axis " + life.axis +
                "'s gain wears to zero at trial " + std::to_string(life.trial) +
                " (bus.scenario); plan at most " + std::to_string(life.trial));
  }
  if (check_only) {
    std::cout << path << ": OK (" << cfg.axes.size() << " axes, "
              << (cfg.bus.backend == daemon::BusBackend::simulated
                      ? "simulated drives"
                      : "SocketCAN " + cfg.bus.interface)
              << ", N = " << cfg.trial.samples << ", period " << cfg.trial.period << " s)\n";
    return 0;
  }

  // Signals are taken by the main thread alone (sigtimedwait); every thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto log = make_logger(cfg.logging.level);
  spdlog::info("akf-ilcd {} on {}: {} axes, N = {}, {} Hz, config {}", AKFILC_VERSION,
               cfg.machine_id, cfg.axes.size(), cfg.trial.samples, 1.0 / cfg.trial.period, path);
  if (cfg.trial.trials == 0 && life.trial >= 0) {
    spdlog::warn(
        "simulated axis {}'s gain wears to zero at trial {}: a run until stopped faults there "
        "(learning diverged); a scenario without wear runs on",
        life.axis, life.trial);
  }

  // The learned state: resume, start fresh, or refuse.
  const std::uint64_t hash = daemon::learning_hash(cfg);
  persistence::LoadResult loaded = persistence::load_state(cfg.state_dir, hash);
  const std::string state_file = persistence::state_path(cfg.state_dir);
  if (loaded.status != persistence::LoadStatus::absent && reset) {
    const std::string aside = state_file + ".reset-" + std::to_string(std::time(nullptr));
    std::error_code ec;
    fs::rename(state_file, aside, ec);
    if (ec) {
      spdlog::error("--reset-learning: cannot move {} aside: {}", state_file, ec.message());
      spdlog::shutdown();
      return 1;
    }
    spdlog::warn("--reset-learning: starting fresh; the previous state is kept as {}", aside);
    loaded.status = persistence::LoadStatus::absent;
  }
  if (loaded.status == persistence::LoadStatus::refused) {
    spdlog::error("{}", loaded.message);
    spdlog::error(
        "refusing to start: the file is kept as it is; run with --reset-learning to start fresh");
    spdlog::shutdown();
    return 2;
  }
  const persistence::LearningState* restored = nullptr;
  if (loaded.status == persistence::LoadStatus::loaded) {
    restored = &loaded.state;
    spdlog::info("resuming from {} at trial {}", state_file, loaded.state.next_trial);
  } else {
    spdlog::info("no learned state in {}: starting at trial 0", cfg.state_dir);
  }

  int exit_code = 0;
  const auto started = std::chrono::steady_clock::now();
  try {
    // The bus: in-process simulated drives, or SocketCAN.
    std::unique_ptr<can::InMemoryBus> memory_bus;
    std::unique_ptr<can::Bus> bus;
    std::unique_ptr<can::Bus> sim_endpoint;
    std::atomic<bool> sim_stop{false};
    std::thread sim_thread;
    std::unique_ptr<drive::DriveSimulator> sim;
    if (cfg.bus.backend == daemon::BusBackend::simulated) {
      memory_bus = std::make_unique<can::InMemoryBus>(1024);
      bus = memory_bus->connect();
      sim_endpoint = memory_bus->connect();
      drive::DriveSimConfig sc = cfg.bus.simulation;
      sc.first_trial = static_cast<int>(restored != nullptr ? restored->next_trial : 0);
      sim = std::make_unique<drive::DriveSimulator>(sc);
      sim_thread = std::thread([&] {
        // Drives answer a SYNC at once on a real bus; the in-process ones run just below the loop
        // (where SCHED_FIFO is permitted), or under load their replies miss the loop's next tick.
        if (cfg.realtime.priority > 1)
          runtime::apply_realtime({cfg.realtime.priority - 1, -1, false});
        sim->run(*sim_endpoint, sim_stop);
      });
      spdlog::info("bus: in-process simulated drives (first trial {})", sc.first_trial);
    } else {
      can::SocketCanOptions o;
      o.interface = cfg.bus.interface;
      for (const auto& a : cfg.axes) {
        o.filters.push_back(can::Filter::exact(0x180 + a.node));
        o.filters.push_back(can::Filter::exact(0x700 + a.node));
        o.filters.push_back(can::Filter::exact(0x080 + a.node));
      }
      bus = std::make_unique<can::SocketCanBus>(o);
      spdlog::info("bus: SocketCAN {}", cfg.bus.interface);
    }

    daemon::Controller ctl(cfg, *bus, restored);
    // systemd (Type=notify): READY, STATUS, the loop-gated WATCHDOG, STOPPING; no-ops elsewhere.
    service::ServiceNotifier notifier;
    if (notifier.watchdog_interval().count() > 0)
      spdlog::info("systemd watchdog {} ms: pinged while the loop advances",
                   notifier.watchdog_interval().count() / 1000);
    // DDS: status for monitors, commands from operators (akf-ilc-ctl), on its own thread. It is
    // created before the drives are brought up, so that a refused DDS configuration stops here.
    std::atomic<bool> stop_command{false};
    ops::StateSnapshot snapshot;
    std::unique_ptr<ops::StatusService> dds;
    if (cfg.dds.enabled) {
      const auto handle = [&](const ops::Command& cmd) -> daemon::CommandResult {
        switch (cmd.kind) {
          case ops::CommandKind::start:
            return ctl.request_start(cmd.trials);
          case ops::CommandKind::pause:
            return ctl.request_pause();
          case ops::CommandKind::resume:
            return ctl.request_resume();
          case ops::CommandKind::reset_learning:
            return ctl.request_reset_learning();
          case ops::CommandKind::stop:
            stop_command.store(true);
            return {true, "stopping: drives quick-stopped and disabled, learned state kept"};
          case ops::CommandKind::reset_fault:
            return ctl.request_reset_fault();
        }
        return {false, "unknown command"};
      };
      try {
        dds = std::make_unique<ops::StatusService>(cfg, ctl.stats(), handle, AKFILC_VERSION);
      } catch (const dds::DdsError& e) {
        spdlog::error("{} (dds section of {})", e.what(), path);
        // Nothing has moved yet (the drives are not brought up): end the simulated ones too.
        sim_stop = true;
        if (sim_thread.joinable()) sim_thread.join();
        spdlog::shutdown();
        return 2;
      }
      spdlog::info("DDS: domain {}, {}, machine id {}", cfg.dds.domain_id,
                   cfg.dds.config_file.empty() ? std::string("Cyclone's default configuration")
                                               : "configuration " + cfg.dds.config_file,
                   cfg.machine_id);
    }
    const auto publish_state = [&](const daemon::Event* e) {
      if (!dds) return;
      if (e != nullptr && e->type == daemon::Event::Type::fault) {
        snapshot.fault = e->reason;
        snapshot.fault_axis = e->axis;
        snapshot.emcy_code = e->code;
        snapshot.fault_value = e->value;
      }
      if (e != nullptr && e->type == daemon::Event::Type::fault_cleared) {
        snapshot.fault = daemon::FaultReason::none;
        snapshot.fault_axis = -1;
        snapshot.emcy_code = 0;
        snapshot.fault_value = 0.0;
      }
      snapshot.state =
          e != nullptr && e->type == daemon::Event::Type::state ? e->state : ctl.state();
      snapshot.trial =
          e != nullptr && e->type == daemon::Event::Type::state ? e->trial : ctl.next_trial();
      snapshot.trials_planned = ctl.trials_planned();
      snapshot.paused = ctl.pause_requested();
      dds->post_state(snapshot);
    };
    ctl.start();
    bool stopping = false;
    std::vector<daemon::TrialReport> reports;
    const auto drain = [&] {
      daemon::Event e;
      while (ctl.pop_event(e)) {
        log_event(e, cfg);
        if (e.type == daemon::Event::Type::state || e.type == daemon::Event::Type::fault ||
            e.type == daemon::Event::Type::fault_cleared)
          publish_state(&e);
        if (e.type == daemon::Event::Type::fault && !stopping &&
            cfg.trial.on_fault == daemon::TrialConfig::OnFault::wait) {
          spdlog::warn(
              "waiting in Fault with the drives disabled: akf-ilc-ctl reset-fault once "
              "the cause is gone (or stop)");
        }
        // Idle after bring-up: the drives are enabled, the start is complete for systemd.
        if (e.type == daemon::Event::Type::state && e.state == daemon::Lifecycle::idle) {
          if (notifier.ready(ctl.cycles()) < 0)
            spdlog::warn("sd_notify READY=1 failed: systemd may time the start out");
        }
        if (const auto line = service::event_status(e, cfg)) notifier.status(*line);
      }
      daemon::TrialReport r;
      while (ctl.pop_report(r)) {
        spdlog::info("trial {:4d}{}  overruns {}  solve {:.3f} ms  {}{}", r.trial, fmt_mae(r, cfg),
                     r.overruns, r.solve_ms, r.predictor.empty() ? "" : r.predictor.front(),
                     r.learned ? "" : "  (not learned)");
        // After a fault, the status keeps saying why rather than the last trial's result.
        if (ctl.fault_reason() == daemon::FaultReason::none)
          notifier.status(service::trial_status(r, cfg));
        if (dds) dds->post_trial(r, ctl.last_traces());
        reports.push_back(r);
      }
      std::string err;
      while (ctl.pop_persist_error(err))
        spdlog::error("persisting the learned state failed: {}", err);
    };
    // 20 ms: how soon a trial report reaches the log and the monitors (DDS) after the learner.
    const timespec wait{0, 20000000};
    while (!ctl.done()) {
      siginfo_t info{};
      const int sig = sigtimedwait(&signals, &info, &wait);
      if (sig == SIGTERM || sig == SIGINT) {
        if (!stopping) {
          stopping = true;
          spdlog::warn("{}: stopping after this sample (a second signal exits at once)",
                       strsignal(sig));
          ctl.request_stop();
          notifier.stopping();
        } else {
          spdlog::error("second signal: exiting now");
          spdlog::shutdown();
          std::_Exit(1);
        }
      }
      if (stop_command.load() && !stopping) {
        stopping = true;
        spdlog::warn("stop command: stopping after this sample");
        ctl.request_stop();
        notifier.stopping();
      }
      drain();
      // A pause or a start changes the plan before it changes the state: tell the monitors now.
      if (dds && (ctl.pause_requested() != snapshot.paused ||
                  ctl.trials_planned() != snapshot.trials_planned)) {
        publish_state(nullptr);
      }
      notifier.poll(ctl.cycles());  // WATCHDOG=1 only if the loop advanced since the last one
      if (ctl.state() == daemon::Lifecycle::fault && !stopping &&
          cfg.trial.on_fault == daemon::TrialConfig::OnFault::exit) {
        // trial.on_fault: exit. A faulted daemon exits (status 3) with the drives disabled and
        // the learned state as persisted; systemd's Restart=on-failure then brings it back,
        // resuming from that state. (on_fault: wait stays for an operator's reset-fault.)
        stopping = true;
        ctl.request_stop();
      }
    }
    notifier.stopping();  // the run has ended (finished, fault or signal): the stop has begun
    // The learner may still be persisting: keep answering signals (a second one exits at once).
    std::atomic<bool> joined{false};
    std::thread joiner([&] {
      ctl.join();
      joined = true;
    });
    while (!joined) {
      siginfo_t info{};
      const int sig = sigtimedwait(&signals, &info, &wait);
      if ((sig == SIGTERM || sig == SIGINT) && stopping) {
        spdlog::error("second signal: exiting now");
        spdlog::shutdown();
        std::_Exit(1);
      }
      if (sig == SIGTERM || sig == SIGINT) stopping = true;
    }
    joiner.join();
    drain();
    const daemon::Lifecycle final_state = ctl.state();
    if (final_state == daemon::Lifecycle::fault) exit_code = 3;

    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                         static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const auto& st = ctl.stats();
    const double cycles = static_cast<double>(std::max<std::uint64_t>(1, st.cycles.load()));
    spdlog::info("summary: {} trials reported, state {}, next trial {}", reports.size(),
                 daemon::to_string(final_state), ctl.next_trial());
    if (!reports.empty()) spdlog::info("summary: final MAE{}", fmt_mae(reports.back(), cfg));
    spdlog::info(
        "summary: loop {} cycles, wake-up latency p50 {:.0f} us p99 {:.0f} us max {:.0f} us, exec "
        "avg {:.1f} us "
        "max {:.1f} us, overruns {}, missing feedback {}, rejected samples {}, saturations {}, "
        "ticks waiting for learning {}, frames rejected {}, late replies {}",
        st.cycles.load(), st.wakeup.quantile_us(0.5), st.wakeup.quantile_us(0.99),
        st.wakeup.max_ns() / 1e3, st.exec_sum_ns.load() / cycles / 1e3, st.exec_max_ns.load() / 1e3,
        st.overruns.load(), st.missing_feedback.load(), st.rejected_samples.load(),
        st.saturations.load(), st.late_inputs.load(), st.rejected_frames.load(),
        st.late_replies.load());
    if (dds) {
      const ops::ServiceCounters dc = dds->counters();
      spdlog::info(
          "summary: DDS commands {} (accepted {}, malformed {}, refused {}, rate-limited {}, "
          "duplicates {}), other machines' {} ignored; samples written {}, dropped {}, write "
          "errors {}",
          dc.commands, dc.accepted, dc.rejected_invalid, dc.rejected_refused, dc.rate_limited,
          dc.duplicates, dc.ignored, dc.written, dc.dropped, dc.write_errors);
    }
    spdlog::info(
        "summary: CPU {:.2f} s in {:.1f} s wall ({:.1f} % of one core, including the simulated "
        "drives)",
        cpu_s, wall_s, 100.0 * cpu_s / std::max(wall_s, 1e-9));
    // One machine-readable line for tools (tools/latency-bench).
    std::printf(
        "LOOPSTATS cycles=%llu p50_us=%.1f p99_us=%.1f max_us=%.1f exec_avg_us=%.2f "
        "exec_max_us=%.2f "
        "overruns=%llu missing=%llu cpu_percent=%.2f\n",
        static_cast<unsigned long long>(st.cycles.load()), st.wakeup.quantile_us(0.5),
        st.wakeup.quantile_us(0.99), static_cast<double>(st.wakeup.max_ns()) / 1e3,
        static_cast<double>(st.exec_sum_ns.load()) / cycles / 1e3,
        static_cast<double>(st.exec_max_ns.load()) / 1e3,
        static_cast<unsigned long long>(st.overruns.load()),
        static_cast<unsigned long long>(st.missing_feedback.load()),
        100.0 * cpu_s / std::max(wall_s, 1e-9));
    std::fflush(stdout);

    if (!out_dir.empty()) {
      fs::create_directories(out_dir);
      std::ofstream t(fs::path(out_dir) / "trials.csv");
      t << "trial,method,axis,mae,learned,overruns,solve_ms,predictor\n" << std::setprecision(10);
      for (const auto& r : reports) {
        for (std::size_t j = 0; j < r.mae.size(); ++j) {
          t << r.trial << ",akf-ilcd," << cfg.axes[j].name << ',' << r.mae[j] << ','
            << (r.learned ? 1 : 0) << ',' << r.overruns << ',' << r.solve_ms << ','
            << (j < r.predictor.size() ? r.predictor[j] : "") << '\n';
        }
      }
      std::ofstream tr(fs::path(out_dir) / "traces.csv");
      tr << "method,axis,k,r,y,y_true,y_filtered,u\n" << std::setprecision(10);
      const auto traces = ctl.last_traces();
      for (std::size_t j = 0; j < traces.size(); ++j) {
        const auto& x = traces[j];
        for (Eigen::Index k = 0; k < x.y.size(); ++k) {
          // The true position is unknown to the controller: y_true stays empty.
          tr << "akf-ilcd," << cfg.axes[j].name << ',' << k << ',' << x.r(k) << ',' << x.y(k)
             << ",," << x.yf(k) << ',';
          if (k < x.u.size()) tr << x.u(k);
          tr << '\n';
        }
      }
      spdlog::info("wrote {}/trials.csv and traces.csv", out_dir);
    }
    sim_stop = true;
    if (sim_thread.joinable()) sim_thread.join();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    exit_code = 1;
  }
  spdlog::shutdown();
  return exit_code;
}

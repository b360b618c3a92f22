// akf-ilcd: the AKF-ILC motion-controller daemon. See docs/daemon.md and docs/configuration.md.
//
//   akf-ilcd [CONFIG.yaml] [--check-config] [--trials N] [--state-dir DIR] [--reset-learning]
//            [--out DIR] [--loopstats] [--version]
//
// Exit status: 0 finished or stopped by a stop signal (SIGTERM, SIGINT, SIGHUP, ...:
// akfilcd/signals.hpp); 2 bad configuration, command line or refused state file; 3 stopped in
// Fault; 4 finished or stopped with learning the state file does not hold (it could not be
// written); 1 anything else.
//
// The pieces are in akfilcd/: options (command line, configuration), state (the learned state),
// bus, dds_link (commands and status), event_pump (the main thread's loop), summary (exit).

#include <chrono>
#include <exception>

#include <spdlog/spdlog.h>

#include "akfilcd/bus.hpp"
#include "akfilcd/dds_link.hpp"
#include "akfilcd/event_pump.hpp"
#include "akfilcd/log.hpp"
#include "akfilcd/options.hpp"
#include "akfilcd/signals.hpp"
#include "akfilcd/state.hpp"
#include "akfilcd/summary.hpp"
#include <akfilc/daemon/controller.hpp>
#include <akfilc/runtime/realtime.hpp>
#include <akfilc/service/notifier.hpp>

#ifndef AKFILC_VERSION
#define AKFILC_VERSION "unknown"
#endif

using namespace akfilc;
using namespace akfilc::apps::akfilcd;

namespace {

/// The run ended (finished or stopped) with learning the state file does not hold.
constexpr int kExitUnsavedLearning = 4;

/// From the bus to the summary; the exit status. Everything it starts is stopped when it returns.
int run(const daemon::DaemonConfig& cfg, const Options& opts, const OpenedState& state,
        const sigset_t& signals) {
  const auto started = std::chrono::steady_clock::now();
  try {
    const persistence::LearningState* restored = state.restored();
    const auto bus = make_bus(cfg, restored != nullptr ? restored->next_trial : 0);
    daemon::Controller ctl(cfg, bus->bus(), restored);
    // systemd (Type=notify): READY, STATUS, the loop-gated WATCHDOG, STOPPING; no-ops elsewhere.
    service::ServiceNotifier notifier;
    if (notifier.watchdog_interval().count() > 0)
      spdlog::info("systemd watchdog {} ms: pinged while the loop advances",
                   notifier.watchdog_interval().count() / 1000);
    // Before the drives are brought up, so that a refused DDS configuration stops here.
    bool refused = false;
    const auto dds = open_dds(cfg, ctl, opts.config_path, AKFILC_VERSION, refused);
    if (refused) return 2;
    ctl.start();
    EventPump pump(cfg, ctl, notifier, dds.get(), signals);
    const auto reports = pump.run();
    print_summary(cfg, ctl, reports, dds.get(), started, opts.loopstats);
    if (!opts.out_dir.empty())
      write_csv(opts.out_dir, cfg, reports, pump.first_traces(), ctl.last_traces());
    if (ctl.state() == daemon::Lifecycle::fault) return 3;
    return ctl.persist_status().unsaved ? kExitUnsavedLearning : 0;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  const Options opts = parse_cli(argc, argv);
  const daemon::DaemonConfig cfg = load_config_or_exit(opts);
  if (opts.check_only) {
    print_config_check(opts.config_path, cfg);
    return 0;
  }
  // Signals are taken by the main thread alone (sigtimedwait); every thread inherits the mask.
  const sigset_t signals = take_signals();
  // Before any thread starts: all but the loop (and the in-process drives) inherit it.
  const bool kept_off = runtime::keep_off_cpu(cfg.realtime.cpu);
  const auto log = make_logger(cfg.logging.level);
  log_start(cfg, opts.config_path, AKFILC_VERSION);
  if (kept_off)
    spdlog::info("realtime.cpu {}: the loop's CPU; the daemon's other threads run elsewhere",
                 cfg.realtime.cpu);
  const OpenedState state = open_state(cfg, opts.reset_learning);
  const int rc = state.exit_code != 0 ? state.exit_code : run(cfg, opts, state, signals);
  spdlog::shutdown();
  return rc;
}

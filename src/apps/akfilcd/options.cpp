#include "options.hpp"

#include <iostream>

#include "../cli.hpp"
#include "../config_exit.hpp"

#ifndef AKFILC_DEFAULT_CONFIG
#define AKFILC_DEFAULT_CONFIG "/etc/akf-ilc/akf-ilcd.yaml"
#endif

namespace akfilc::apps::akfilcd {

namespace {

constexpr const char* kUsage =
    "usage: akf-ilcd [CONFIG.yaml] [--check-config] [--trials N] [--state-dir DIR]\n"
    "                [--reset-learning] [--out DIR] [--loopstats]\n"
    "  --check-config    validate the configuration and exit (0 valid, 2 not)\n"
    "  --trials N        number of trials (0: until stopped), overrides trial.trials\n"
    "  --state-dir DIR   where the learned state lives, overrides state_dir\n"
    "  --reset-learning  start fresh; an existing state file is kept aside, not deleted\n"
    "  --out DIR         write trials.csv and traces.csv (for tools/plot-experiment) there\n"
    "  --loopstats       at exit, one machine-readable line on stdout: LOOPSTATS cycles=...\n"
    "  --help            this text\n"
    "  --version         the version and the git revision it was built from\n"
    "The AKF-ILC motion-controller daemon: drives the CANopen axes of CONFIG.yaml (default\n"
    "" AKFILC_DEFAULT_CONFIG
    ") trial after trial, learns between trials, reports over DDS.\n"
    "SIGTERM, SIGINT, SIGHUP, SIGQUIT, SIGXCPU, SIGPWR: stop after the current sample (drives\n"
    "quick-stopped, state persisted); a second one exits at once.\n"
    "Exit status: 0 finished or stopped by a signal or command; 2 bad configuration, command\n"
    "line or refused state file; 3 stopped in Fault; 4 finished or stopped with learning the\n"
    "state file does not hold (its writes failed); 1 anything else.\n";

const Cli kCli("akf-ilcd", kUsage);

}  // namespace

Options parse_cli(int argc, char** argv) {
  enum : int { kCheck = 1000, kTrials, kStateDir, kReset, kOut, kLoopstats };
  const auto own = {Option{"check-config", kCheck, no_argument},
                    Option{"trials", kTrials},
                    Option{"state-dir", kStateDir},
                    Option{"reset-learning", kReset, no_argument},
                    Option{"out", kOut},
                    Option{"loopstats", kLoopstats, no_argument}};
  Options o;
  const int first = kCli.options(argc, argv, own, [&](int c, const char* arg) {
    switch (c) {
      case kCheck:
        o.check_only = true;
        break;
      case kTrials:
        if (!parse_whole(arg, o.trials) || o.trials < 0 || o.trials > 100000000)
          kCli.usage_error(std::string("--trials: expected a whole number >= 0, got '") + arg +
                           "'");
        break;
      case kStateDir:
        o.state_dir = arg;
        break;
      case kReset:
        o.reset_learning = true;
        break;
      case kOut:
        o.out_dir = arg;
        break;
      case kLoopstats:
        o.loopstats = true;
        break;
    }
  });
  if (argc - first > 1) kCli.usage_error("expected at most one configuration file");
  o.config_path = first < argc ? argv[first] : AKFILC_DEFAULT_CONFIG;
  return o;
}

daemon::DaemonConfig load_config_or_exit(const Options& opts) {
  daemon::DaemonConfig cfg =
      load_or_exit("akf-ilcd", [&] { return daemon::load_daemon_config(opts.config_path); });
  if (opts.trials >= 0) cfg.trial.trials = static_cast<int>(opts.trials);
  if (!opts.state_dir.empty()) cfg.state_dir = opts.state_dir;
  const daemon::GainLifetime life = daemon::simulated_gain_lifetime(cfg);
  if (opts.trials > 0 && life.trial >= 0 && opts.trials > life.trial) {
    // As the loader refuses trial.trials beyond the simulated tool's life.
    kCli.usage_error("--trials " + std::to_string(opts.trials) + ": the simulated axis " +
                     life.axis + "'s gain wears to zero at trial " + std::to_string(life.trial) +
                     " (bus.scenario); plan at most " + std::to_string(life.trial));
  }
  return cfg;
}

void print_config_check(const std::string& path, const daemon::DaemonConfig& cfg) {
  std::cout << path << ": OK (" << cfg.axes.size() << " axes, "
            << (cfg.bus.backend == daemon::BusBackend::simulated ? "simulated drives"
                                                                 : "SocketCAN " + cfg.bus.interface)
            << ", N = " << cfg.trial.samples << ", period " << cfg.trial.period << " s)\n";
}

}  // namespace akfilc::apps::akfilcd

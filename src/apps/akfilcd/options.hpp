#pragma once
// akf-ilcd's command line and configuration: what main reads before anything starts.

#include <string>

#include <akfilc/daemon/config.hpp>

namespace akfilc::apps::akfilcd {

struct Options {
  std::string config_path;
  bool check_only = false;
  bool reset_learning = false;
  long trials = -1;  ///< -1: trial.trials from the file
  std::string state_dir;
  std::string out_dir;
  bool loopstats = false;  ///< the machine-readable LOOPSTATS line on stdout at exit
};

/// The command line; --help and usage errors exit here (0 and 2).
Options parse_cli(int argc, char** argv);

/// The configuration file with the command line's overrides applied; exits 2 if it is refused.
daemon::DaemonConfig load_config_or_exit(const Options& opts);

/// --check-config's one line on stdout.
void print_config_check(const std::string& path, const daemon::DaemonConfig& cfg);

}  // namespace akfilc::apps::akfilcd

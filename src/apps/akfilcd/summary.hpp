#pragma once
// What akf-ilcd says at exit: the summary lines, LOOPSTATS for tools (--loopstats), and --out's
// CSV files.

#include <chrono>
#include <string>
#include <vector>

#include "dds_link.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>

namespace akfilc::apps::akfilcd {

/// The summary lines (log) and, with `loopstats`, the LOOPSTATS line (stdout); `dds` may be null.
void print_summary(const daemon::DaemonConfig& cfg, const daemon::Controller& ctl,
                   const std::vector<daemon::TrialReport>& reports, const DdsLink* dds,
                   std::chrono::steady_clock::time_point started, bool loopstats);

/// trials.csv and traces.csv in `dir` (the columns tools/plot-experiment reads): the traces of
/// the run's first trial (`first`, when another than the last) and of its last one.
void write_csv(const std::string& dir, const daemon::DaemonConfig& cfg,
               const std::vector<daemon::TrialReport>& reports,
               const std::vector<daemon::Controller::Trace>& first,
               const std::vector<daemon::Controller::Trace>& last);

}  // namespace akfilc::apps::akfilcd

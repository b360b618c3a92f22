#pragma once
// akf-ilcd's log: the logger, the start line, and one line per controller event.

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>

namespace akfilc::apps::akfilcd {

/// An asynchronous stderr logger as the default logger (the loop thread must never wait on it).
std::shared_ptr<spdlog::logger> make_logger(const std::string& level);

/// The first lines: version, machine, configuration; a warning if the run must fault.
void log_start(const daemon::DaemonConfig& cfg, const std::string& path, const char* version);

void log_event(const daemon::Event& e, const daemon::DaemonConfig& c);

/// "  X 1.23e-05  Y ...": a trial's MAE per axis.
std::string fmt_mae(const daemon::TrialReport& r, const daemon::DaemonConfig& c);

}  // namespace akfilc::apps::akfilcd

#pragma once
// The main thread while the controller runs: its events and trial reports to the log, systemd
// and DDS; a stop signal (signals.hpp) and the operators' stop command to a stop after the current
// sample.

#include <signal.h>
#include <string>
#include <vector>

#include "dds_link.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>
#include <akfilc/service/notifier.hpp>

namespace akfilc::apps::akfilcd {

class EventPump {
 public:
  /// `dds` may be null (dds.enabled false).
  EventPump(const daemon::DaemonConfig& cfg, daemon::Controller& ctl,
            service::ServiceNotifier& notifier, DdsLink* dds, const sigset_t& signals)
      : cfg_(cfg), ctl_(ctl), notifier_(notifier), dds_(dds), signals_(signals) {}

  /// Until the controller is done and joined; returns every trial's report. A second signal
  /// exits the process at once (status 1).
  std::vector<daemon::TrialReport> run();
  /// The traces of the first trial reported (empty before it), for --out's traces.csv.
  const std::vector<daemon::Controller::Trace>& first_traces() const { return first_traces_; }

 private:
  void drain();
  void on_event(const daemon::Event& e);
  void on_report(const daemon::TrialReport& r);
  /// The learned state's standing changed (a write failed or succeeded, a hold began or ended).
  void on_persist(const daemon::PersistStatus& now);
  /// STATUS= `line`, with what the persistence adds while the learned state is not on disk.
  void set_status(const std::string& line);
  /// Waits up to the pump's period for a signal; the first stops the run, a second exits.
  void wait_for_signal();
  void stop();
  /// The learner may still be persisting: signals are still answered while it is joined.
  void join();

  const daemon::DaemonConfig& cfg_;
  daemon::Controller& ctl_;
  service::ServiceNotifier& notifier_;
  DdsLink* dds_;
  const sigset_t& signals_;
  bool stopping_ = false;
  std::vector<daemon::TrialReport> reports_;
  std::vector<daemon::Controller::Trace> first_traces_;
  daemon::PersistStatus persist_;
  std::string status_line_;
};

}  // namespace akfilc::apps::akfilcd

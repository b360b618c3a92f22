#pragma once
// The daemon's end of DDS: operators' commands dispatched to the controller, and the state, trial
// results and counters handed to ops::StatusService for the monitors.

#include <atomic>
#include <memory>

#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>
#include <akfilc/ops/status_service.hpp>

namespace akfilc::apps::akfilcd {

class DdsLink {
 public:
  /// Starts the DDS thread; throws dds::DdsError when Cyclone refuses the configuration.
  DdsLink(const daemon::DaemonConfig& cfg, daemon::Controller& ctl, const char* version);
  DdsLink(const DdsLink&) = delete;
  DdsLink& operator=(const DdsLink&) = delete;

  /// An operator's stop command arrived (the main thread stops the run).
  bool stop_requested() const { return stop_command_.load(); }

  /// The controller's state for the monitors: `e` a state, fault or fault-cleared event, or
  /// nullptr for the controller's state as it is now.
  void publish_state(const daemon::Event* e);
  /// A pause or a start changes the plan before it changes the state: tells the monitors at once.
  void publish_if_plan_changed();
  void post_trial(const daemon::TrialReport& r) { service_->post_trial(r, ctl_.last_traces()); }
  void count_persist_failure() { service_->count_persist_failure(); }
  ops::ServiceCounters counters() const { return service_->counters(); }

 private:
  /// On the DDS thread.
  daemon::CommandResult dispatch(const ops::Command& cmd);

  daemon::Controller& ctl_;
  std::atomic<bool> stop_command_{false};
  ops::StateSnapshot snapshot_;
  std::unique_ptr<ops::StatusService> service_;  // last: its thread calls dispatch()
};

/// A DdsLink if cfg.dds.enabled (else nullptr), logging where it listens. Sets `refused` and
/// returns nullptr when the DDS configuration is refused (`path`: the daemon's configuration).
std::unique_ptr<DdsLink> open_dds(const daemon::DaemonConfig& cfg, daemon::Controller& ctl,
                                  const std::string& path, const char* version, bool& refused);

}  // namespace akfilc::apps::akfilcd

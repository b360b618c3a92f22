#include "dds_link.hpp"

#include <spdlog/spdlog.h>

#include <akfilc/dds/domain.hpp>

namespace akfilc::apps::akfilcd {

DdsLink::DdsLink(const daemon::DaemonConfig& cfg, daemon::Controller& ctl, const char* version)
    : ctl_(ctl),
      service_(std::make_unique<ops::StatusService>(
          cfg, ctl.stats(), [this](const ops::Command& c) { return dispatch(c); }, version)) {}

daemon::CommandResult DdsLink::dispatch(const ops::Command& cmd) {
  switch (cmd.kind) {
    case ops::CommandKind::start:
      return ctl_.request_start(cmd.trials);
    case ops::CommandKind::pause:
      return ctl_.request_pause();
    case ops::CommandKind::resume:
      return ctl_.request_resume();
    case ops::CommandKind::reset_learning:
      return ctl_.request_reset_learning();
    case ops::CommandKind::stop:
      stop_command_.store(true);
      return {true, "stopping: drives quick-stopped and disabled, learned state kept"};
    case ops::CommandKind::reset_fault:
      return ctl_.request_reset_fault();
  }
  return {false, "unknown command"};
}

void DdsLink::publish_state(const daemon::Event* e) {
  using T = daemon::Event::Type;
  if (e != nullptr && e->type == T::fault) {
    snapshot_.fault = e->reason;
    snapshot_.fault_axis = e->axis;
    snapshot_.emcy_code = e->code;
    snapshot_.fault_value = e->value;
  }
  if (e != nullptr && e->type == T::fault_cleared) {
    snapshot_.fault = daemon::FaultReason::none;
    snapshot_.fault_axis = -1;
    snapshot_.emcy_code = 0;
    snapshot_.fault_value = 0.0;
  }
  const bool state_event = e != nullptr && e->type == T::state;
  snapshot_.state = state_event ? e->state : ctl_.state();
  snapshot_.trial = state_event ? e->trial : ctl_.next_trial();
  snapshot_.trials_planned = ctl_.trials_planned();
  snapshot_.paused = ctl_.pause_requested();
  snapshot_.persist = ctl_.persist_status();
  service_->post_state(snapshot_);
}

void DdsLink::publish_if_plan_changed() {
  if (ctl_.pause_requested() != snapshot_.paused ||
      ctl_.trials_planned() != snapshot_.trials_planned) {
    publish_state(nullptr);
  }
}

std::unique_ptr<DdsLink> open_dds(const daemon::DaemonConfig& cfg, daemon::Controller& ctl,
                                  const std::string& path, const char* version, bool& refused) {
  refused = false;
  if (!cfg.dds.enabled) return nullptr;
  std::unique_ptr<DdsLink> link;
  try {
    link = std::make_unique<DdsLink>(cfg, ctl, version);
  } catch (const dds::DdsError& e) {
    spdlog::error("{} (dds section of {})", e.what(), path);
    refused = true;
    return nullptr;
  }
  spdlog::info("DDS: domain {}, {}, machine id {}", cfg.dds.domain_id,
               cfg.dds.config_file.empty() ? std::string("Cyclone's default configuration")
                                           : "configuration " + cfg.dds.config_file,
               cfg.machine_id);
  return link;
}

}  // namespace akfilc::apps::akfilcd

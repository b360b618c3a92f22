#pragma once
// What `systemctl status akf-ilcd` shows (STATUS=): the latest trial's result, or the latest
// news from the loop. One line each, written for an operator at the machine.

#include <optional>
#include <string>

#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/controller.hpp>

namespace akfilc::service {

/// "trial 12: MAE X 1.2e-04 Y 2.3e-05", with " (not learned)" for a trial not learned from.
std::string trial_status(const daemon::TrialReport& report, const daemon::DaemonConfig& config);

/// The status line for a loop event, or nothing for events that would only churn it: every
/// trial passes Homing, Running and Learning, and the trial's own line says more than those.
/// A fault names its reason, axis and trial, so that `systemctl status` of a failed unit tells
/// why it stopped.
std::optional<std::string> event_status(const daemon::Event& event,
                                        const daemon::DaemonConfig& config);

/// Where the state file stands, for an operator: "the state on disk resumes at trial 3 (learned
/// up to trial 2)", or that there is none.
std::string on_disk_text(const daemon::PersistStatus& persist);

/// What STATUS= adds while the learned state is not on disk (a restart would lose it): "" when it
/// is, else "; LEARNED STATE NOT SAVED (why): <on_disk_text>", or "HOLDING AT HOME" with
/// trial.on_persist_failure: pause.
std::string persist_note(const daemon::PersistStatus& persist);

}  // namespace akfilc::service

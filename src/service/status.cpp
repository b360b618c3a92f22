#include "akfilc/service/status.hpp"

#include <cstdio>

namespace akfilc::service {

namespace {

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1e", v);
  return buf;
}

std::string axis_name(int axis, const daemon::DaemonConfig& c) {
  if (axis < 0 || static_cast<std::size_t>(axis) >= c.axes.size()) return "";
  return " on axis " + c.axes[static_cast<std::size_t>(axis)].name;
}

}  // namespace

std::string trial_status(const daemon::TrialReport& r, const daemon::DaemonConfig& c) {
  std::string s = "trial " + std::to_string(r.trial) + ": MAE";
  for (std::size_t j = 0; j < r.mae.size(); ++j) {
    s += ' ';
    s += j < c.axes.size() ? c.axes[j].name : std::to_string(j);
    s += ' ';
    s += sci(r.mae[j]);
  }
  if (!r.learned) s += " (not learned)";
  return s;
}

std::optional<std::string> event_status(const daemon::Event& e, const daemon::DaemonConfig& c) {
  using T = daemon::Event::Type;
  using L = daemon::Lifecycle;
  const std::string trial = std::to_string(e.trial);
  switch (e.type) {
    case T::state:
      switch (e.state) {
        case L::init:
        case L::homing:
        case L::running:
        case L::learning:
          return std::nullopt;  // per-trial churn: the trial's line says more
        case L::fault:
          return std::nullopt;  // the fault event before it carries the reason
        case L::connecting:
          return std::string("bringing the drives up (NMT start, CiA 402 to Operation enabled)");
        case L::idle:
          return "drives enabled, at trial " + trial;
        case L::finished:
          return "finished (next trial " + trial + ")";
        case L::stopped:
          return "stopped in trial " + trial + "; drives disabled";
        default:
          // Any other state is shown by name.
          return std::string(daemon::to_string(e.state)) + " (trial " + trial + ")";
      }
    case T::fault: {
      std::string s =
          "FAULT in trial " + trial + ": " + daemon::to_string(e.reason) + axis_name(e.axis, c);
      if (e.reason == daemon::FaultReason::emcy) {
        char code[16];
        std::snprintf(code, sizeof code, "0x%04X", static_cast<unsigned>(e.code));
        s += std::string(" (error code ") + code + ")";
      } else if (e.reason == daemon::FaultReason::following_error) {
        char v[32];
        std::snprintf(v, sizeof v, "%.4f", e.value);
        s += std::string(" (") + v + " m)";
      }
      return s + "; drives quick-stopped and disabled";
    }
    case T::learning_late:
      return "learning is late for trial " + trial + ": the axes wait at home";
    case T::trial_rejected:
      return "trial " + trial + " had too many missing or rejected samples: not learned from";
    case T::fault_cleared:
      return std::string("fault reset by command (") + daemon::to_string(e.reason) +
             "): bringing the drives up again, trial " + trial + " runs again";
    default:
      // realtime (logged, and the journal shows it) and any other event type.
      return std::nullopt;
  }
}

std::string on_disk_text(const daemon::PersistStatus& p) {
  if (p.on_disk_next_trial < 0) return "no learned state on disk (a restart starts at trial 0)";
  if (p.on_disk_next_trial == 0) return "the state on disk resumes at trial 0 (nothing learned)";
  const std::string next = std::to_string(p.on_disk_next_trial);
  return "the state on disk resumes at trial " + next + " (learned up to trial " +
         std::to_string(p.on_disk_next_trial - 1) + ")";
}

std::string persist_note(const daemon::PersistStatus& p) {
  if (!p.unsaved) return "";
  return std::string(p.holding ? "; HOLDING AT HOME until the learned state can be written ("
                               : "; LEARNED STATE NOT SAVED (") +
         p.last_error + "): " + on_disk_text(p);
}

}  // namespace akfilc::service

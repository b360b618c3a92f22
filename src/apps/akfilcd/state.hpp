#pragma once
// The learned state at start: resumed, started fresh (--reset-learning), or refused.

#include <akfilc/daemon/config.hpp>
#include <akfilc/persistence/state_file.hpp>

namespace akfilc::apps::akfilcd {

struct OpenedState {
  int exit_code = 0;  ///< not 0: the daemon must not start (2 refused, 1 not set aside)
  persistence::LoadResult loaded;

  /// What the controller resumes from, or nullptr (start at trial 0).
  const persistence::LearningState* restored() const {
    return loaded.status == persistence::LoadStatus::loaded ? &loaded.state : nullptr;
  }
};

/// Loads the state of cfg.state_dir, logging what it does; `reset` moves an existing file aside.
OpenedState open_state(const daemon::DaemonConfig& cfg, bool reset);

}  // namespace akfilc::apps::akfilcd

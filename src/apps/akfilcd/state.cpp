#include "state.hpp"

#include <ctime>
#include <filesystem>

#include <spdlog/spdlog.h>

namespace akfilc::apps::akfilcd {

OpenedState open_state(const daemon::DaemonConfig& cfg, bool reset) {
  OpenedState out;
  out.loaded = persistence::load_state(cfg.state_dir, daemon::learning_hash(cfg));
  persistence::LoadResult& loaded = out.loaded;
  const std::string state_file = persistence::state_path(cfg.state_dir);
  if (loaded.status != persistence::LoadStatus::absent && reset) {
    const std::string aside = state_file + ".reset-" + std::to_string(std::time(nullptr));
    std::error_code ec;
    std::filesystem::rename(state_file, aside, ec);
    if (ec) {
      spdlog::error("--reset-learning: cannot move {} aside: {}", state_file, ec.message());
      out.exit_code = 1;
      return out;
    }
    spdlog::warn("--reset-learning: starting fresh; the previous state is kept as {}", aside);
    loaded.status = persistence::LoadStatus::absent;
  }
  if (loaded.status == persistence::LoadStatus::refused) {
    spdlog::error("{}", loaded.message);
    spdlog::error(
        "refusing to start: the file is kept as it is; run with --reset-learning to start fresh");
    out.exit_code = 2;
  } else if (loaded.status == persistence::LoadStatus::loaded) {
    spdlog::info("resuming from {} at trial {}", state_file, loaded.state.next_trial);
  } else {
    spdlog::info("no learned state in {}: starting at trial 0", cfg.state_dir);
  }
  return out;
}

}  // namespace akfilc::apps::akfilcd

# The daemon akf-ilcd. Each part is its own block; the daemon's other files join this list later.

# --- akfilc_daemon_config: the daemon's YAML configuration (docs/configuration.md) -------------
# A library of its own so that the tests and `akf-ilcd --check-config` validate a file without
# linking the loop, the threads or the bus.
# The simulated backend's section reads its scenario with the simulation's loader (PRIVATE: the
# header holds only the plain DriveSimConfig).
add_library(akfilc_daemon_config STATIC config.cpp config_bus.cpp config_axes.cpp config_trial.cpp
                                        config_learning.cpp config_commissioning.cpp)
add_library(akfilc::daemon_config ALIAS akfilc_daemon_config)
target_link_libraries(akfilc_daemon_config PUBLIC akfilc_core akfilc_drive
                      PRIVATE akfilc_simulation akfilc_config akfilc_warnings)
# --- end akfilc_daemon_config ----------------------------------------------------------------

# --- akfilc_daemon: the loop thread, the learning thread, lifecycle and safety ----------------
add_library(akfilc_daemon STATIC
  lifecycle.cpp
  trial_handoff.cpp
  trial_loop.cpp
  loop_trial.cpp
  trial_learner.cpp
  controller.cpp
  controller_commands.cpp
)
add_library(akfilc::daemon ALIAS akfilc_daemon)
target_link_libraries(akfilc_daemon PUBLIC akfilc_daemon_config akfilc_persistence akfilc_runtime
                      PRIVATE akfilc_warnings)

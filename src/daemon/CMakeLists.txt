# The daemon akf-ilcd. Each part is its own block; the daemon's other files join this list later.

# --- akfilc_daemon_config: the daemon's YAML configuration (docs/configuration.md) -------------
# A library of its own so that the tests and `akf-ilcd --check-config` validate a file without
# linking the loop, the threads or the bus.
add_library(akfilc_daemon_config STATIC config.cpp)
add_library(akfilc::daemon_config ALIAS akfilc_daemon_config)
target_link_libraries(akfilc_daemon_config PUBLIC akfilc_drive PRIVATE akfilc_warnings)
# --- end akfilc_daemon_config ----------------------------------------------------------------

# --- akfilc_runtime: real-time set-up and the loop's clock (no maths, no bus) ---------------
add_library(akfilc_runtime STATIC ../runtime/realtime.cpp)
target_include_directories(akfilc_runtime PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(akfilc_runtime PUBLIC Threads::Threads PRIVATE akfilc_warnings)

# --- akfilc_daemon: the loop thread, the learning thread, lifecycle and safety ----------------
add_library(akfilc_daemon STATIC controller.cpp)
add_library(akfilc::daemon ALIAS akfilc_daemon)
target_link_libraries(akfilc_daemon PUBLIC akfilc_daemon_config akfilc_persistence akfilc_runtime
                      PRIVATE akfilc_warnings)

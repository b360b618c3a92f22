# The real akf-ilcd as a separate process: signals (every one that would end it), kill -9,
# --check-config, refused state files, an unwritable state directory (label daemon), and over vcan0 against akf-ilc-drive-sim (label hil, run in tools/vcan-vm).
set(_akfilcd_process_defs
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DAEMON_PATH="$<TARGET_FILE:akf-ilcd>"
  AKFILC_DRIVE_SIM_PATH="$<TARGET_FILE:akf-ilc-drive-sim>"
  AKFILC_ARTIFACT_DIR="${PROJECT_BINARY_DIR}/artifacts")

add_executable(akfilc_daemon_process_tests daemon_process_test.cpp daemon_signals_test.cpp
               daemon_persist_test.cpp daemon_homing_test.cpp)
target_link_libraries(akfilc_daemon_process_tests PRIVATE akfilc_daemon GTest::gtest_main
                      akfilc_warnings)
target_compile_definitions(akfilc_daemon_process_tests PRIVATE ${_akfilcd_process_defs})
add_dependencies(akfilc_daemon_process_tests akf-ilcd)
gtest_discover_tests(akfilc_daemon_process_tests PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)

add_executable(akfilc_daemon_hil_tests daemon_hil_test.cpp daemon_recovery_hil_test.cpp
               daemon_csp_hil_test.cpp daemon_wt_hil_test.cpp daemon_order_hil_test.cpp)
target_link_libraries(akfilc_daemon_hil_tests PRIVATE akfilc_daemon akfilc_experiment GTest::gtest_main
                      akfilc_warnings)
# The operators' tools over DDS take part too (nlohmann-json reads the monitor's --json).
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(akfilc_daemon_hil_tests PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(akfilc_daemon_hil_tests PRIVATE ${_akfilcd_process_defs}
  AKFILC_MONITOR_PATH="$<TARGET_FILE:akf-ilc-monitor>" AKFILC_CTL_PATH="$<TARGET_FILE:akf-ilc-ctl>")
add_dependencies(akfilc_daemon_hil_tests akf-ilcd akf-ilc-drive-sim akf-ilc-monitor akf-ilc-ctl)
gtest_discover_tests(akfilc_daemon_hil_tests PROPERTIES LABELS hil DISCOVERY_TIMEOUT 60)

# Issue 6 over vcan: frame loss and glitched positions injected by akf-ilc-drive-sim (label hil).
add_executable(akfilc_daemon_loss_hil_tests daemon_loss_hil_test.cpp)
target_link_libraries(akfilc_daemon_loss_hil_tests PRIVATE akfilc_daemon akfilc_experiment
                      GTest::gtest_main nlohmann_json::nlohmann_json akfilc_warnings)
target_compile_definitions(akfilc_daemon_loss_hil_tests PRIVATE ${_akfilcd_process_defs}
  AKFILC_MONITOR_PATH="$<TARGET_FILE:akf-ilc-monitor>")
add_dependencies(akfilc_daemon_loss_hil_tests akf-ilcd akf-ilc-drive-sim akf-ilc-monitor)
gtest_discover_tests(akfilc_daemon_loss_hil_tests PROPERTIES LABELS hil DISCOVERY_TIMEOUT 60)

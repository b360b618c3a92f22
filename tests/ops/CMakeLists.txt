# akf-ilc-monitor and akf-ilc-ctl (label dds): their modules in-process, and the real tools
# against the real akf-ilcd as separate processes. Every test uses a DDS domain of its own
# (100..119 are tests/ops'), and everything runs on loopback only: the daemon's YAML names
# config/dds/loopback.xml, the tools get it with --dds-config, and CYCLONEDDS_URI points at it
# too for anything that might create a participant with Cyclone's defaults. The exception is
# default_dds_test.cpp: the shipped domain 0 and no DDS options at all, as a user runs the tools.

# ops::CommandGate alone (label unit): de-duplication, per-writer rate limits and the log
# throttle with a stepped clock, no DDS.
if(TARGET akfilc_command_gate)
  add_executable(akfilc_command_gate_tests command_gate_test.cpp)
  target_link_libraries(akfilc_command_gate_tests PRIVATE akfilc_command_gate spdlog::spdlog
                        GTest::gtest_main akfilc_warnings)
  gtest_discover_tests(akfilc_command_gate_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()

if(NOT TARGET akf-ilc-monitor OR NOT TARGET akf-ilc-ctl OR NOT TARGET akf-ilcd)
  return()
endif()
find_package(nlohmann_json 3.2 REQUIRED)
set(_akfilc_ops_env "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/dds/loopback.xml")

add_executable(akfilc_dds_tools_tests dds_tools_test.cpp)
target_link_libraries(akfilc_dds_tools_tests PRIVATE akfilc_dds_tools nlohmann_json::nlohmann_json
                      GTest::gtest_main akfilc_warnings)
target_compile_definitions(akfilc_dds_tools_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# (DISCOVERY_TIMEOUT after PROPERTIES: it ends the property list, so a property after it is lost.)
gtest_discover_tests(akfilc_dds_tools_tests PROPERTIES LABELS dds
                     ENVIRONMENT "${_akfilc_ops_env}" DISCOVERY_TIMEOUT 60)

# An older daemon's akfilc/loop_stats (the type before LoopStats.service), for the compatibility
# test of the monitor.
idlc_generate(TARGET akfilc_loop_stats_v1_idl
              FILES ${CMAKE_CURRENT_SOURCE_DIR}/akfilc_loop_stats_v1.idl)
add_executable(old_loop_stats_writer old_loop_stats_writer.c)
target_link_libraries(old_loop_stats_writer PRIVATE akfilc_loop_stats_v1_idl CycloneDDS::ddsc)
target_include_directories(old_loop_stats_writer PRIVATE ${CMAKE_CURRENT_BINARY_DIR})

add_executable(akfilc_ops_process_tests ops_monitor_process_test.cpp ops_ctl_process_test.cpp
               dds_abuse_test.cpp dds_flood_test.cpp
               default_dds_test.cpp ops_persist_test.cpp)
target_link_libraries(akfilc_ops_process_tests PRIVATE akfilc_dds_tools akfilc_persistence
                      nlohmann_json::nlohmann_json GTest::gtest_main akfilc_warnings)
target_compile_definitions(akfilc_ops_process_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DAEMON_PATH="$<TARGET_FILE:akf-ilcd>"
  AKFILC_MONITOR_PATH="$<TARGET_FILE:akf-ilc-monitor>"
  AKFILC_CTL_PATH="$<TARGET_FILE:akf-ilc-ctl>"
  AKFILC_OLD_WRITER_PATH="$<TARGET_FILE:old_loop_stats_writer>")
add_dependencies(akfilc_ops_process_tests akf-ilcd akf-ilc-monitor akf-ilc-ctl
                 old_loop_stats_writer)
# Each test starts its own daemon (three threads, one of them SCHED_FIFO at 500 Hz): 60 s is
# ample for the longest (pause, resume, reset, start: about 10 s alone).
gtest_discover_tests(akfilc_ops_process_tests PROPERTIES LABELS dds TIMEOUT 60
                     ENVIRONMENT "${_akfilc_ops_env}" DISCOVERY_TIMEOUT 60)

# The daemon's DDS thread in-process (ops::StatusService with a stand-in controller): counters by
# reason, per-writer rate limits, the log under a flood.
add_executable(akfilc_status_service_tests status_service_test.cpp)
target_link_libraries(akfilc_status_service_tests PRIVATE akfilc_ops spdlog::spdlog
                      nlohmann_json::nlohmann_json GTest::gtest_main akfilc_warnings)
target_compile_definitions(akfilc_status_service_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DAEMON_PATH="$<TARGET_FILE:akf-ilcd>"
  AKFILC_MONITOR_PATH="$<TARGET_FILE:akf-ilc-monitor>"
  AKFILC_CTL_PATH="$<TARGET_FILE:akf-ilc-ctl>")
gtest_discover_tests(akfilc_status_service_tests PROPERTIES LABELS dds TIMEOUT 60
                     ENVIRONMENT "${_akfilc_ops_env}" DISCOVERY_TIMEOUT 60)


add_executable(akfilc_daemon_tests daemon_test.cpp daemon_commands_test.cpp
                                   daemon_recovery_test.cpp daemon_bad_input_test.cpp
                                   daemon_lockstep_test.cpp trial_handoff_test.cpp
                                   daemon_commissioning_test.cpp daemon_csp_test.cpp
                                   daemon_axes_test.cpp daemon_order_test.cpp
                                   realtime_cpu_test.cpp)
target_link_libraries(akfilc_daemon_tests PRIVATE akfilc_daemon akfilc_experiment akfilc_test_support
                      GTest::gtest_main akfilc_warnings)
# The hand-off is the daemon's own type (src/daemon), tested from its header.
target_include_directories(akfilc_daemon_tests PRIVATE ${PROJECT_SOURCE_DIR}/src/daemon)
target_compile_definitions(akfilc_daemon_tests PRIVATE AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(akfilc_daemon_tests PROPERTIES LABELS daemon DISCOVERY_TIMEOUT 60)
# A stalling machine, for checking by hand that these tests do not depend on the load
# (docs/testing.md, "Tests under load"); not a test itself.
add_executable(akfilc_stall_load ../support/stall_load.cpp)
target_link_libraries(akfilc_stall_load PRIVATE Threads::Threads akfilc_warnings)

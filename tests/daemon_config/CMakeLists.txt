# The daemon's configuration loader: shipped files, a corpus of broken files, the learning hash.
add_executable(akfilc_daemon_config_tests daemon_config_test.cpp broken_config_test.cpp
               eds_config_test.cpp placeholders_test.cpp
               drive_mode_test.cpp)
target_link_libraries(akfilc_daemon_config_tests PRIVATE akfilc_daemon_config GTest::gtest_main
                      akfilc_warnings)
target_compile_definitions(akfilc_daemon_config_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(akfilc_daemon_config_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

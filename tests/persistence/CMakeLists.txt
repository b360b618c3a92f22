# The state file: round trip, damage refusal, SIGKILL atomicity, error messages (label unit).
# zlib directly too: tests reseal edited files to reach the checks behind the checksum.
find_package(ZLIB REQUIRED)
add_executable(akfilc_persistence_tests state_file_test.cpp state_file_crash_test.cpp)
target_link_libraries(akfilc_persistence_tests PRIVATE akfilc::persistence ZLIB::ZLIB
                      GTest::gtest_main akfilc_warnings)
gtest_discover_tests(akfilc_persistence_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

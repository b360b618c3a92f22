# The soak (label soak): minutes long, alone on the machine (RUN_SERIAL), run by tools/test after
# the other host tests. AKFILC_SOAK_SECONDS sets its length (default 120 s).
add_executable(akfilc_soak_tests soak_test.cpp)
target_link_libraries(akfilc_soak_tests PRIVATE akfilc_daemon akfilc_test_support GTest::gtest_main
                      akfilc_warnings)
target_include_directories(akfilc_soak_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/daemon)
target_compile_definitions(akfilc_soak_tests PRIVATE AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(akfilc_soak_tests PROPERTIES LABELS soak RUN_SERIAL TRUE TIMEOUT 1800
                     DISCOVERY_TIMEOUT 60)

# akf-ilc-exporter and the Prometheus side of a shop floor.
#   fleet.rules.check / fleet.rules.test (label unit): promtool accepts the shipped alert rules,
#       and its unit tests (akf-ilc.rules.test.yml) make each alert fire and clear.
#   akfilc_fleet_tests (label unit): the fleet model, samples in, exposition text out.
#   akfilc_fleet_process_tests (label dds): the real daemons, exporter and Prometheus server over
#       loopback, DDS domains 160..169 (tests/ops has 100..119, others 150.. and 180..).
if(NOT TARGET akf-ilc-exporter)
  return()
endif()
find_program(AKFILC_PROMTOOL promtool REQUIRED)       # Debian's prometheus (tools/install-deps)
find_program(AKFILC_PROMETHEUS prometheus REQUIRED)
add_test(NAME fleet.rules.check
         COMMAND ${AKFILC_PROMTOOL} check rules ${PROJECT_SOURCE_DIR}/share/prometheus/akf-ilc.rules.yml)
add_test(NAME fleet.rules.test
         COMMAND ${AKFILC_PROMTOOL} test rules ${CMAKE_CURRENT_SOURCE_DIR}/akf-ilc.rules.test.yml)
set_tests_properties(fleet.rules.check fleet.rules.test PROPERTIES LABELS unit TIMEOUT 60)

add_executable(akfilc_fleet_tests fleet_test.cpp)
target_link_libraries(akfilc_fleet_tests PRIVATE akfilc_exporter GTest::gtest_main akfilc_warnings)
gtest_discover_tests(akfilc_fleet_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

find_package(nlohmann_json 3.2 REQUIRED)
add_executable(akfilc_fleet_process_tests prometheus_test.cpp shop_floor_test.cpp)
target_link_libraries(akfilc_fleet_process_tests PRIVATE nlohmann_json::nlohmann_json
                      GTest::gtest_main akfilc_warnings)
target_compile_definitions(akfilc_fleet_process_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DAEMON_PATH="$<TARGET_FILE:akf-ilcd>"
  AKFILC_MONITOR_PATH="$<TARGET_FILE:akf-ilc-monitor>"
  AKFILC_CTL_PATH="$<TARGET_FILE:akf-ilc-ctl>"
  AKFILC_EXPORTER_PATH="$<TARGET_FILE:akf-ilc-exporter>"
  AKFILC_PROMETHEUS_PATH="${AKFILC_PROMETHEUS}")
add_dependencies(akfilc_fleet_process_tests akf-ilcd akf-ilc-exporter)
# The floor: eight daemons (each three threads, one SCHED_FIFO at 500 Hz), about 30 s with the
# killed daemon's 10 s lease; Prometheus' start and its scrapes about 15 s.
gtest_discover_tests(akfilc_fleet_process_tests PROPERTIES LABELS dds TIMEOUT 120
                     ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/config/dds/loopback.xml"
                     DISCOVERY_TIMEOUT 60)

# akf-ilcd under systemd (label service): the unit file (systemd-analyze verify and security),
# the sd_notify protocol of the notifier and the watchdog gate, the in-process Controller whose
# loop is stalled on purpose, the real akf-ilcd talking to a test-bound NOTIFY_SOCKET, and its log
# lines' priorities when its stderr is the journal (JOURNAL_STREAM).

# --- the unit ------------------------------------------------------------------------------
# `verify` wants ExecStart's binary to exist: a copy of the unit whose ExecStart is the build's
# akf-ilcd (configured from the same template, so the copy cannot drift from the real one).
function(akfilc_configure_test_unit)
  set(CMAKE_INSTALL_FULL_BINDIR "$<TARGET_FILE_DIR:akf-ilcd>")  # local to this function
  configure_file(${PROJECT_SOURCE_DIR}/systemd/akf-ilcd.service.in
                 ${CMAKE_CURRENT_BINARY_DIR}/unit-template/akf-ilcd.service @ONLY)
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/unit/akf-ilcd.service
       INPUT ${CMAKE_CURRENT_BINARY_DIR}/unit-template/akf-ilcd.service)
endfunction()
akfilc_configure_test_unit()

add_test(NAME service.unit_verify
         COMMAND ${CMAKE_COMMAND} -DMODE=verify
                 -DUNIT=${CMAKE_CURRENT_BINARY_DIR}/unit/akf-ilcd.service
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/unit-broken
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.cmake)
add_test(NAME service.unit_security
         COMMAND ${CMAKE_COMMAND} -DMODE=security -DUNIT=${PROJECT_BINARY_DIR}/systemd/akf-ilcd.service
                 -DMAX=2.5 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_unit.cmake)
set_tests_properties(service.unit_verify service.unit_security PROPERTIES LABELS service)

# --- the notifier, the gate, the stalled loop (in-process) -----------------------------------
add_executable(akfilc_service_tests watchdog_gate_test.cpp notifier_test.cpp status_test.cpp
               watchdog_stall_test.cpp journal_test.cpp)
target_link_libraries(akfilc_service_tests PRIVATE akfilc_service GTest::gtest_main
                      akfilc_warnings)
target_compile_definitions(akfilc_service_tests PRIVATE AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(akfilc_service_tests PROPERTIES LABELS service DISCOVERY_TIMEOUT 60)

# --- the real akf-ilcd and a NOTIFY_SOCKET ---------------------------------------------------
add_executable(akfilc_service_process_tests notify_process_test.cpp journal_process_test.cpp)
target_link_libraries(akfilc_service_process_tests PRIVATE akfilc_daemon GTest::gtest_main
                      akfilc_warnings)
target_compile_definitions(akfilc_service_process_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" AKFILC_DAEMON_PATH="$<TARGET_FILE:akf-ilcd>")
add_dependencies(akfilc_service_process_tests akf-ilcd)
gtest_discover_tests(akfilc_service_process_tests PROPERTIES LABELS service DISCOVERY_TIMEOUT 60)

add_executable(akfilc_drive_tests drive_protocol_test.cpp drive_fault_options_test.cpp
               sdo_client_test.cpp commissioning_test.cpp eds_test.cpp
  object_dictionary_test.cpp software_limits_test.cpp homing_test.cpp)
target_link_libraries(akfilc_drive_tests PRIVATE akfilc_drive akfilc_simulation GTest::gtest_main akfilc_warnings)
target_compile_definitions(akfilc_drive_tests PRIVATE AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DRIVE_SIM_PATH="$<TARGET_FILE:akf-ilc-drive-sim>")
add_dependencies(akfilc_drive_tests akf-ilc-drive-sim)  # its command line is tested too
gtest_discover_tests(akfilc_drive_tests PROPERTIES LABELS drive DISCOVERY_TIMEOUT 60)

# Over a real vcan: the master here, akf-ilc-drive-sim and candump as separate processes.
add_executable(akfilc_drive_vcan_tests drive_vcan_test.cpp)
target_link_libraries(akfilc_drive_vcan_tests PRIVATE akfilc_drive akfilc_simulation GTest::gtest_main
                      akfilc_warnings)
target_compile_definitions(akfilc_drive_vcan_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DRIVE_SIM_PATH="$<TARGET_FILE:akf-ilc-drive-sim>"
  AKFILC_ARTIFACT_DIR="${PROJECT_BINARY_DIR}/artifacts")
add_dependencies(akfilc_drive_vcan_tests akf-ilc-drive-sim)
gtest_discover_tests(akfilc_drive_vcan_tests PROPERTIES LABELS vcan DISCOVERY_TIMEOUT 60)

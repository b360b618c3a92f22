# Checked against a CANopen stack nobody here wrote: python-canopen (outside the repository, in
# ../shared/interop/python-canopen or $AKFILC_PYTHON_CANOPEN) on Debian's python3-can. Every test
# skips, saying why, when either is missing, and the vcan ones without vcan0 (docs/testing.md).
# Debian's python3 first: python3-can is a Debian package, a pyenv interpreter does not see it.
find_program(AKFILC_INTEROP_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT AKFILC_INTEROP_PYTHON)
  find_program(AKFILC_INTEROP_PYTHON NAMES python3 REQUIRED)
endif()

# (a) The shipped EDS as canopen.import_od reads it, against our EDS loader, the simulated drive's
# dictionary and what akf-ilcd commissions. No CAN needed: it runs with the host tests. (One
# label: gtest_discover_tests of CMake 3.25 flattens a list of labels.)
find_package(nlohmann_json 3 REQUIRED)
add_executable(akfilc_interop_eds_tests interop_eds_test.cpp)
target_link_libraries(akfilc_interop_eds_tests PRIVATE akfilc_drive akfilc_simulation
                      nlohmann_json::nlohmann_json GTest::gtest_main akfilc_warnings)
target_compile_definitions(akfilc_interop_eds_tests PRIVATE
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" AKFILC_INTEROP_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  AKFILC_INTEROP_PYTHON="${AKFILC_INTEROP_PYTHON}")
gtest_discover_tests(akfilc_interop_eds_tests TEST_PREFIX interop.
                     PROPERTIES LABELS interop SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
                     DISCOVERY_TIMEOUT 60)

# (b) canopen's RemoteNode and BaseNode402 as the master of akf-ilc-drive-sim over vcan0.
add_test(NAME interop.python_canopen_master_of_drive_sim
         COMMAND ${AKFILC_INTEROP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/drive_sim_master_test.py
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:akf-ilc-drive-sim>)
# (c) akf-ilcd as the master of a canopen LocalNode with the CiA 402 peer of cia402_peer.py.
add_test(NAME interop.akf_ilcd_master_of_python_canopen_drive
         COMMAND ${AKFILC_INTEROP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon_master_test.py
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:akf-ilcd>)
# ... and a write that drive refuses: Fault commissioning naming it, nothing that moves sent.
add_test(NAME interop.akf_ilcd_refused_by_python_canopen_drive
         COMMAND ${AKFILC_INTEROP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/daemon_master_test.py
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:akf-ilcd> --refused-write)
set_tests_properties(interop.python_canopen_master_of_drive_sim
                     interop.akf_ilcd_master_of_python_canopen_drive
                     interop.akf_ilcd_refused_by_python_canopen_drive
                     PROPERTIES LABELS "vcan;interop" SKIP_RETURN_CODE 77 TIMEOUT 120
                                ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

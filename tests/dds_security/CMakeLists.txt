# DDS Security (label dds): the real akf-ilcd on a test PKI made by tools/make-dds-pki at test
# time (no keys in the repository); peers with and without the permission to command it.
set(_akfilc_security_defs
  AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AKFILC_DAEMON_PATH="$<TARGET_FILE:akf-ilcd>")

add_executable(akfilc_dds_security_tests dds_security_test.cpp)
target_link_libraries(akfilc_dds_security_tests PRIVATE akfilc_dds GTest::gtest_main
                      akfilc_warnings)
target_compile_definitions(akfilc_dds_security_tests PRIVATE ${_akfilc_security_defs})
add_dependencies(akfilc_dds_security_tests akf-ilcd)
gtest_discover_tests(akfilc_dds_security_tests PROPERTIES LABELS dds TIMEOUT 180
                     DISCOVERY_TIMEOUT 60)

# The same PKI through akf-ilc-ctl, when the build has it.
if(TARGET akf-ilc-ctl)
  add_executable(akfilc_dds_security_ctl_tests dds_security_ctl_test.cpp)
  target_link_libraries(akfilc_dds_security_ctl_tests PRIVATE GTest::gtest_main akfilc_warnings)
  target_compile_definitions(akfilc_dds_security_ctl_tests PRIVATE ${_akfilc_security_defs}
                             AKFILC_CTL_PATH="$<TARGET_FILE:akf-ilc-ctl>")
  add_dependencies(akfilc_dds_security_ctl_tests akf-ilcd akf-ilc-ctl)
  gtest_discover_tests(akfilc_dds_security_ctl_tests PROPERTIES LABELS dds TIMEOUT 180
                       DISCOVERY_TIMEOUT 60)
endif()

# The embeddable core from outside (label unit): install, find_package(akfilc), one learning
# step per trial (tests/sdk/sdk_test.sh). Not in sanitizer or fuzz builds: their libakfilc_core.a
# needs the sanitizer runtime, which a consumer's plain build does not link.
if(NOT AKFILC_SANITIZE AND NOT AKFILC_BUILD_FUZZERS)
  add_test(NAME sdk.find_package_and_learn
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sdk_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(sdk.find_package_and_learn PROPERTIES LABELS unit TIMEOUT 300)
endif()

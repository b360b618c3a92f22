# libFuzzer targets (AKFILC_BUILD_FUZZERS=ON with clang; the top-level CMakeLists.txt compiles
# everything of such a build with -fsanitize=fuzzer-no-link,address,undefined). tools/fuzz
# builds and runs them; each reads its seeds from corpus/<target>/ and its dictionary from
# dict/<target>.dict.
#
#   fuzz_canopen        CAN frames -> the CANopen/CiA 402 codec and drive::CanMaster on an
#                       in-memory bus
#   fuzz_daemon_config  YAML bytes -> load_daemon_config and load_scenario
#   fuzz_state_file     bytes -> parse_state (raw and resealed), the round trip, load_state
#   fuzz_seeds          not a fuzzer: writes the seeds of fuzz_canopen and fuzz_state_file
set(AKFILC_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

function(akfilc_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${F_LIBS} akfilc_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  # Regression run in ctest: every committed input once (-runs=0 executes the corpus and stops;
  # it writes nothing into the corpus directory), failing on any crash, leak or timeout.
  set(dict ${AKFILC_FUZZ_DIR}/dict/${name}.dict)
  set(dict_arg)
  if(EXISTS ${dict})
    set(dict_arg -dict=${dict})
  endif()
  add_test(NAME ${name}_corpus
           COMMAND ${name} -runs=0 -timeout=10 -rss_limit_mb=2048 ${dict_arg}
                   -artifact_prefix=${CMAKE_BINARY_DIR}/artifacts/ctest-${name}-
                   ${AKFILC_FUZZ_DIR}/corpus/${name})
  set_tests_properties(${name}_corpus PROPERTIES LABELS fuzz TIMEOUT 600)
endfunction()

file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/artifacts)

akfilc_fuzzer(fuzz_canopen LIBS akfilc_drive akfilc_simulation)
akfilc_fuzzer(fuzz_daemon_config LIBS akfilc_daemon_config akfilc_simulation yaml-cpp)
find_package(ZLIB REQUIRED)
akfilc_fuzzer(fuzz_state_file LIBS akfilc_persistence ZLIB::ZLIB)

add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE akfilc_daemon_config akfilc_persistence akfilc_can
                      akfilc_warnings)

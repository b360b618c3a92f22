add_library(akfilc_test_support STATIC ${PROJECT_SOURCE_DIR}/tests/support/alloc_counter.cpp)
target_include_directories(akfilc_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(akfilc_test_support PUBLIC ${CMAKE_DL_LIBS} Threads::Threads)

# One executable per area of the core; all registered with ctest (label: unit).
function(akfilc_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE akfilc_experiment akfilc_test_support GTest::gtest_main
                        akfilc_warnings)
  target_compile_definitions(${name} PRIVATE AKFILC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             AKFILC_SIM_PATH="$<TARGET_FILE:akf-ilc-sim>")
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

akfilc_unit_test(test_plant test_plant.cpp test_reference.cpp)
akfilc_unit_test(test_lifted test_lifted.cpp test_solvers.cpp)
akfilc_unit_test(test_estimation test_estimation.cpp test_predictor.cpp test_structure_check.cpp)
akfilc_unit_test(test_learning test_diagnostics.cpp test_experiment.cpp test_state_export.cpp
                 test_missing_samples.cpp test_trial_learning.cpp test_within_trial.cpp
                 test_within_trial_experiment.cpp
                 test_candidate_tracking.cpp test_learning_bandwidth.cpp)
akfilc_unit_test(test_sim_cli test_sim_cli.cpp)
add_dependencies(test_sim_cli akf-ilc-sim)

# akf-ilc-sim on the shipped scenarios writes what it wrote when these files were made (all six
# methods, the scenarios' own 50 trials): a refactoring that changes a number changes behaviour.
# Regenerate only for an intended change, and say why in the commit:
#   akf-ilc-sim config/scenarios/S.yaml --out tests/golden/S --methods pid,norm-ilc,akf-hold,\
#     akf-trend,akf-auto,oracle --quiet   (then delete traces.csv)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(scenario paper repetitive)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${scenario})
  add_test(NAME golden.${scenario}
           COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:akf-ilc-sim>
                   -DSCENARIO=${PROJECT_SOURCE_DIR}/config/scenarios/${scenario}.yaml
                   -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/${scenario} -DOUT=${out}
                   -DPYTHON=${Python3_EXECUTABLE}
                   -DCOMPARE=${CMAKE_CURRENT_SOURCE_DIR}/compare_csv.py
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_golden.cmake)
  set_tests_properties(golden.${scenario} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()
# Every CSV file the tools write parses in an RFC 4180 reader with a full row everywhere.
add_test(NAME csv.readable
         COMMAND ${CMAKE_COMMAND} -DSIM=$<TARGET_FILE:akf-ilc-sim> -DDAEMON=$<TARGET_FILE:akf-ilcd>
                 -DSOURCE=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/csv
                 -DPYTHON=${Python3_EXECUTABLE} -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_csv.py
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_csv.cmake)
set_tests_properties(csv.readable PROPERTIES LABELS unit TIMEOUT 300)
# The acceptance bounds of docs/experiment.md over the scenario library: seeds 1-3 in the
# default run (about 20 s), seeds 1-10 behind the label experiment (tools/test runs it in CI).
foreach(variant quick full)
  set(seeds 1-3)
  set(label unit)
  if(variant STREQUAL full)
    set(seeds 1-10)
    set(label experiment)
  endif()
  add_test(NAME experiment.acceptance_${variant}
           COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/experiment-table
                   --sim $<TARGET_FILE:akf-ilc-sim> --out ${CMAKE_CURRENT_BINARY_DIR}/library-${variant}
                   --seeds ${seeds} --check --bounds ${CMAKE_CURRENT_SOURCE_DIR}/bounds.csv)
  set_tests_properties(experiment.acceptance_${variant} PROPERTIES LABELS ${label} TIMEOUT 600)
endforeach()
# Issue 11's no-divergence rule: with the within-trial correction no trial's MAE above 2x the same
# trial's without it, 100 trials, seeds 1-30, on the robustness scenarios (the issue's and two
# milder ones) and the higher-order axes with and without variation. Not on resonant and
# delay-second-order, where auto's own switch timing decides single trials (docs/experiment.md).
set(no_divergence delay lag unmodelled-resonance lag-mild resonance-mild second-order third-order
    random-walk second-order-repetitive random-walk-first-order)
list(JOIN no_divergence "," no_divergence)
add_test(NAME experiment.within_trial_no_divergence
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/within-trial-table
                 --sim $<TARGET_FILE:akf-ilc-sim> --out ${CMAKE_CURRENT_BINARY_DIR}/no-divergence
                 --seeds 1-30 --trials 100 --max-trial-ratio 2 --scenarios ${no_divergence})
set_tests_properties(experiment.within_trial_no_divergence PROPERTIES LABELS experiment
                     TIMEOUT 900)
# tools/run-experiment from a fresh clone (builds akf-ilc-sim in a folder of its own: minutes).
add_test(NAME experiment.fresh_clone
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fresh_experiment.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/fresh)
set_tests_properties(experiment.fresh_clone PROPERTIES LABELS experiment TIMEOUT 1800)

# Runs akf-ilc-sim on one scenario and compares its trials.csv and summary.csv with the golden
# copies (see CMakeLists.txt).
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${SIM} ${SCENARIO} --out ${OUT}
                        --methods pid,norm-ilc,akf-hold,akf-trend,akf-auto,oracle --quiet
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "akf-ilc-sim ${SCENARIO} failed (${rc})")
endif()
foreach(file trials.csv summary.csv)
  execute_process(COMMAND ${PYTHON} ${COMPARE} ${EXPECTED}/${file} ${OUT}/${file}
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${file} of ${SCENARIO} is not what it was")
  endif()
endforeach()

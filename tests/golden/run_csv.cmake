# Every CSV the tools write, read by Python's csv module (check_csv.py): akf-ilc-sim's trials,
# traces, summary and parameters files on the paper scenario (long enough for `auto` to follow
# trend on several parameters, whose label holds commas), its sweep file, and akf-ilcd's trials
# and traces files from a short run on the in-process drives (faster loop, no DDS).
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN} failed (${rc}):\n${out}")
  endif()
endfunction()
run(${SIM} ${SOURCE}/config/scenarios/paper.yaml --out ${OUT}/sim --trials 12 --quiet
    --methods pid,norm-ilc,akf-hold,akf-trend,akf-auto,oracle)
run(${SIM} ${SOURCE}/config/scenarios/paper.yaml --out ${OUT}/sweep --trials 3 --quiet
    --sweep 10,1000)
file(READ ${SOURCE}/config/default.yaml cfg)
foreach(pair "state_dir: out/state|state_dir: ${OUT}/state" "samples: 200|samples: 50"
             "period: 0.01 |period: 0.002 " "trials: 50|trials: 8" "max_step: 0.01 |max_step: 0.05 "
             "lock_memory: true|lock_memory: false"
             "config: dds/loopback.xml|config: ${SOURCE}/config/dds/loopback.xml"
             "  enabled: true                    # false: no DDS|  enabled: false  # no DDS")
  string(REPLACE "|" ";" fromto "${pair}")
  list(GET fromto 0 from)
  list(GET fromto 1 to)
  string(FIND "${cfg}" "${from}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "config/default.yaml has no '${from}' any more: update run_csv.cmake")
  endif()
  string(REPLACE "${from}" "${to}" cfg "${cfg}")
endforeach()
file(WRITE ${OUT}/akf-ilcd.yaml "${cfg}")
run(${DAEMON} ${OUT}/akf-ilcd.yaml --out ${OUT}/daemon)
run(${PYTHON} ${CHECK} ${OUT}/sim ${OUT}/sweep ${OUT}/daemon)

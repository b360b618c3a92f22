# Checks of the configured systemd unit, run by CTest as `cmake -DMODE=... -P check_unit.cmake`.
#
#   MODE=verify    UNIT=<unit with ExecStart at the build's akf-ilcd> WORK=<scratch folder>
#     `systemd-analyze verify` must exit 0 and say nothing about the unit. It exits 0 even for
#     an unknown directive or a value it cannot parse (it only warns and ignores the line), so
#     any line naming the unit fails the test. A copy with a deliberately unknown directive
#     must be flagged, or the check itself is not working.
#
#   MODE=security  UNIT=<the unit as installed> MAX=<highest acceptable exposure, e.g. 2.5>
#     `systemd-analyze security --offline=true` must rate the unit MAX or better (lower is
#     better), and the hardening must not have taken away what the daemon needs: real-time
#     scheduling, locked memory, SocketCAN (AF_CAN, the analyser's "other" families), UDP for
#     DDS, netlink, AF_UNIX, the host's network.

cmake_minimum_required(VERSION 3.25)

find_program(SYSTEMD_ANALYZE systemd-analyze)
if(NOT SYSTEMD_ANALYZE)
  message(FATAL_ERROR "systemd-analyze not found (Debian package systemd; tools/install-deps)")
endif()
if(NOT EXISTS "${UNIT}")
  message(FATAL_ERROR "no unit at ${UNIT}")
endif()
get_filename_component(unit_name "${UNIT}" NAME)

# Runs `systemd-analyze verify` on `unit`; sets `${out_rc}` and `${out_text}` (stdout+stderr).
function(analyze_verify unit out_rc out_text)
  execute_process(COMMAND ${SYSTEMD_ANALYZE} verify "${unit}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE text ERROR_VARIABLE text)
  set(${out_rc} "${rc}" PARENT_SCOPE)
  set(${out_text} "${text}" PARENT_SCOPE)
endfunction()

# The lines of `text` that name the unit (systemd prefixes its complaints with the file or unit).
function(lines_about text name out)
  string(REPLACE "\n" ";" lines "${text}")
  set(hits "")
  foreach(line IN LISTS lines)
    string(FIND "${line}" "${name}" at)
    if(NOT at EQUAL -1)
      string(APPEND hits "${line}\n")
    endif()
  endforeach()
  set(${out} "${hits}" PARENT_SCOPE)
endfunction()

if(MODE STREQUAL "verify")
  analyze_verify("${UNIT}" rc text)
  message(STATUS "systemd-analyze verify ${UNIT}: exit ${rc}\n${text}")
  lines_about("${text}" "${unit_name}" complaints)
  if(NOT rc EQUAL 0 OR NOT complaints STREQUAL "")
    message(FATAL_ERROR "systemd-analyze verify rejects or warns about the unit:\n${text}")
  endif()

  # The negative control: the same unit with an unknown directive in [Service].
  file(READ "${UNIT}" unit_text)
  string(REPLACE "[Service]\n" "[Service]\nAkfIlcNoSuchDirective=yes\n" broken "${unit_text}")
  if(broken STREQUAL unit_text)
    message(FATAL_ERROR "the unit has no [Service] section")
  endif()
  file(REMOVE_RECURSE "${WORK}")
  file(MAKE_DIRECTORY "${WORK}")
  file(WRITE "${WORK}/${unit_name}" "${broken}")
  analyze_verify("${WORK}/${unit_name}" rc text)
  lines_about("${text}" "AkfIlcNoSuchDirective" flagged)
  if(flagged STREQUAL "")
    message(FATAL_ERROR "the negative control passed: systemd-analyze verify did not flag an "
                        "unknown directive, so this test cannot see one (exit ${rc}):\n${text}")
  endif()
  message(STATUS "negative control flagged as expected: ${flagged}")

elseif(MODE STREQUAL "security")
  execute_process(COMMAND ${SYSTEMD_ANALYZE} security --offline=true --no-pager "${UNIT}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE text ERROR_VARIABLE err)
  message(STATUS "systemd-analyze security --offline=true ${UNIT}: exit ${rc}\n${text}${err}")
  # systemd prints the exposure with one decimal, e.g. "Overall exposure level for x: 1.9 OK".
  string(REGEX MATCH "Overall exposure level for [^:]+: ([0-9]+)\\.([0-9])" found "${text}")
  if(NOT found)
    message(FATAL_ERROR "no overall exposure level in the output (exit ${rc})")
  endif()
  math(EXPR tenths "${CMAKE_MATCH_1} * 10 + ${CMAKE_MATCH_2}")
  string(REGEX MATCH "^([0-9]+)\\.([0-9])$" max_ok "${MAX}")
  if(NOT max_ok)
    message(FATAL_ERROR "MAX must be like 2.5, not '${MAX}'")
  endif()
  math(EXPR max_tenths "${CMAKE_MATCH_1} * 10 + ${CMAKE_MATCH_2}")
  if(tenths GREATER max_tenths)
    message(FATAL_ERROR "exposure ${found}: worse than ${MAX}")
  endif()
  message(STATUS "exposure ${tenths}/10, at most ${MAX} required")

  # What must stay allowed, by the analyser's own reading of the unit (its JSON: "set": false
  # means the restriction is not in force).
  execute_process(COMMAND ${SYSTEMD_ANALYZE} security --offline=true --json=short "${UNIT}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE json ERROR_VARIABLE err)
  string(JSON n ERROR_VARIABLE jerr LENGTH "${json}")
  if(jerr)
    message(FATAL_ERROR "systemd-analyze security --json=short: ${jerr}\n${err}")
  endif()
  set(must_be_open
      RestrictRealtime                            # SCHED_FIFO for the loop thread
      CapabilityBoundingSet_CAP_SYS_NICE_RESOURCE # CAP_SYS_NICE: SCHED_FIFO as user akf-ilc
      CapabilityBoundingSet_CAP_IPC_LOCK          # mlockall
      AmbientCapabilities                         # the two above, for a non-root user
      SystemCallFilter_resources                  # sched_setscheduler, sched_setaffinity
      RestrictAddressFamilies_OTHER               # AF_CAN (SocketCAN)
      RestrictAddressFamilies_AF_INET_INET6       # DDS over UDP
      RestrictAddressFamilies_AF_NETLINK          # interface lookup
      RestrictAddressFamilies_AF_UNIX             # sd_notify, the journal
      PrivateNetwork                              # SocketCAN and DDS live in the host's netns
      IPAddressDeny)                              # DDS reaches the other machines
  set(seen "")
  math(EXPR last "${n} - 1")
  foreach(i RANGE ${last})
    string(JSON field GET "${json}" ${i} json_field)
    string(JSON set GET "${json}" ${i} set)
    if(field IN_LIST must_be_open)
      list(APPEND seen ${field})
      if(set)
        message(FATAL_ERROR "${field} is restricted: the daemon needs it (see the unit's comments)")
      endif()
    endif()
  endforeach()
  foreach(field IN LISTS must_be_open)
    if(NOT field IN_LIST seen)
      message(FATAL_ERROR "systemd-analyze security reported no ${field}")
    endif()
  endforeach()
  # The analyser lumps AF_CAN with every other family: check the unit names it, too.
  file(STRINGS "${UNIT}" families REGEX "^RestrictAddressFamilies=")
  file(STRINGS "${UNIT}" ambient REGEX "^AmbientCapabilities=")
  if(NOT families MATCHES "AF_CAN" OR NOT ambient MATCHES "CAP_SYS_NICE" OR
     NOT ambient MATCHES "CAP_IPC_LOCK")
    message(FATAL_ERROR "the unit no longer grants AF_CAN, CAP_SYS_NICE and CAP_IPC_LOCK:\n"
                        "${families}\n${ambient}")
  endif()
else()
  message(FATAL_ERROR "MODE must be verify or security, not '${MODE}'")
endif()

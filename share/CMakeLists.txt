# The man pages and the bash completion of the six programs, both generated from, or read from,
# each program's own --help, so that neither can drift from the program.
#
# Man pages: help2man runs `PROGRAM --help` and `PROGRAM --version` after the program is built
# and adds man/akf-ilc.h2m (FILES, SEE ALSO); installed gzipped to CMAKE_INSTALL_MANDIR/man1.
# Completion: bash-completion/akf-ilc, one file for every program (it reads their --help at
# completion time), installed under each program's name where bash-completion looks for it.
option(AKFILC_BUILD_MAN "Generate the man pages with help2man (tools/install-deps installs it)" ON)

set(_programs akf-ilcd akf-ilc-monitor akf-ilc-ctl akf-ilc-exporter akf-ilc-sim akf-ilc-drive-sim)
set(_name_akf-ilcd "AKF-ILC motion-controller daemon (norm-optimal ILC with adaptive Kalman filtering)")
set(_name_akf-ilc-monitor "watch akf-ilcd controllers over DDS")
set(_name_akf-ilc-ctl "send one operator command to an akf-ilcd over DDS")
set(_name_akf-ilc-exporter "every akf-ilcd of a DDS domain as Prometheus metrics")
set(_name_akf-ilc-sim "the offline AKF-ILC experiment on simulated plants")
set(_name_akf-ilc-drive-sim "simulated CANopen CiA 402 drives on a SocketCAN interface")

set(_man_pages "")
set(_built_programs "")
foreach(_p IN LISTS _programs)
  if(TARGET ${_p})
    list(APPEND _built_programs ${_p})
  endif()
endforeach()

if(AKFILC_BUILD_MAN)
  find_program(AKFILC_HELP2MAN help2man REQUIRED)
  foreach(_p IN LISTS _built_programs)
    set(_page ${CMAKE_CURRENT_BINARY_DIR}/man/${_p}.1)
    # Debian installs man pages compressed (policy 12.1); -n: no time stamp, reproducible.
    add_custom_command(
      OUTPUT ${_page} ${_page}.gz
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/man
      COMMAND ${AKFILC_HELP2MAN} --no-info --section 1 --name "${_name_${_p}}"
              --source "akf-ilc ${PROJECT_VERSION}" --manual "akf-ilc manual"
              --include ${CMAKE_CURRENT_SOURCE_DIR}/man/akf-ilc.h2m --output ${_page}
              $<TARGET_FILE:${_p}>
      COMMAND sh -c "gzip -9n -c '${_page}' > '${_page}.gz'"
      DEPENDS ${_p} ${CMAKE_CURRENT_SOURCE_DIR}/man/akf-ilc.h2m
      COMMENT "man page ${_p}.1 (help2man)" VERBATIM)
    list(APPEND _man_pages ${_page}.gz)
  endforeach()
  add_custom_target(akfilc_man ALL DEPENDS ${_man_pages})
  install(FILES ${_man_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()

foreach(_p IN LISTS _built_programs)
  install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/bash-completion/akf-ilc
          DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME ${_p})
endforeach()
set(AKFILC_MAN_DIR ${CMAKE_CURRENT_BINARY_DIR}/man PARENT_SCOPE)

# akf-ilc-exporter's alert rules for a site's Prometheus (rule_files:), tests/fleet checks them.
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/prometheus/akf-ilc.rules.yml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/akf-ilc/prometheus)

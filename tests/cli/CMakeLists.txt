# The six programs' --version, man pages and bash completion (label cli; tests/cli/cli_test.sh).
set(_cli_args $<TARGET_FILE_DIR:akf-ilcd> ${PROJECT_VERSION} ${AKFILC_GIT_REVISION}
              ${AKFILC_MAN_DIR} ${PROJECT_SOURCE_DIR}/share/bash-completion/akf-ilc)
set(_modes version completion)
if(AKFILC_BUILD_MAN)
  list(APPEND _modes man)
endif()
foreach(_mode IN LISTS _modes)
  add_test(NAME cli.${_mode} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${_mode} ${_cli_args})
  set_tests_properties(cli.${_mode} PROPERTIES LABELS cli TIMEOUT 60)
endforeach()

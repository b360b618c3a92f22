# The production floor links nothing offline: the controller's CANopen master, the daemon and
# akf-ilcd never link the offline experiment, and the master does not link the simulation
# either. At generate time every target of src/ writes its direct links (PRIVATE and PUBLIC,
# generator expressions evaluated) to floor_links.txt; check_floor.cmake follows them from each
# floor target and prints the chain to any forbidden library it reaches.

set(_akfilc_link_lines "")
function(_akfilc_collect_links dir)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "UTILITY")
      continue()
    endif()
    # An alias (akfilc::daemon) names the same library as its target.
    string(REGEX REPLACE "^akfilc_" "akfilc::" alias ${t})
    if(NOT alias STREQUAL t AND TARGET ${alias})
      string(APPEND _akfilc_link_lines "alias ${alias} ${t}\n")
    endif()
    string(APPEND _akfilc_link_lines
           "links ${t} $<TARGET_PROPERTY:${t},LINK_LIBRARIES>;"
           "$<TARGET_PROPERTY:${t},INTERFACE_LINK_LIBRARIES>\n")
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(s IN LISTS subdirs)
    _akfilc_collect_links(${s})
  endforeach()
  set(_akfilc_link_lines "${_akfilc_link_lines}" PARENT_SCOPE)
endfunction()
_akfilc_collect_links(${PROJECT_SOURCE_DIR}/src)

set(_akfilc_links_file ${CMAKE_CURRENT_BINARY_DIR}/floor_links.txt)
file(GENERATE OUTPUT ${_akfilc_links_file} CONTENT "${_akfilc_link_lines}")

add_test(NAME architecture_floor_links_nothing_offline
         COMMAND ${CMAKE_COMMAND} -DLINKS=${_akfilc_links_file}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_floor.cmake)
set_tests_properties(architecture_floor_links_nothing_offline PROPERTIES LABELS unit)

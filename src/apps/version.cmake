# The revision the programs are built from, for their --version: `git rev-parse` at configure
# time, "unknown" outside a git checkout (a source tarball) or without git. CMake configures again
# when HEAD or the branch it names moves, so that a commit is not reported as its parent.
# Included by the top-level CMakeLists.txt (tests/cli compares the programs' output with it).
set(AKFILC_GIT_REVISION "unknown")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _rev
                  RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_rc EQUAL 0 AND _rev)
    set(AKFILC_GIT_REVISION "${_rev}")
    foreach(_ref HEAD "")
      if(_ref STREQUAL "")
        execute_process(COMMAND ${GIT_EXECUTABLE} symbolic-ref -q HEAD
                        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _ref
                        OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      endif()
      if(_ref)
        execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path ${_ref}
                        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _path
                        OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
        if(_path AND EXISTS "${_path}")
          set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
                       "${_path}")
        endif()
      endif()
    endforeach()
  endif()
endif()
configure_file(${CMAKE_CURRENT_LIST_DIR}/version.hpp.in
               ${PROJECT_BINARY_DIR}/src/apps/generated/akfilc_version.hpp @ONLY)

# The embeddable learning core (docs/embedding.md): `cmake --install` puts akfilc_core's static
# library, the headers of its five folders and a CMake package in place, so that another
# controller's build can use `find_package(akfilc)` and link `akfilc::core`. Only the core: it
# has no I/O, no threads and depends on Eigen alone. Included from the top-level CMakeLists.txt.
include(CMakePackageConfigHelpers)

set(AKFILC_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/akfilc)
set_target_properties(akfilc_core PROPERTIES EXPORT_NAME core)
# The warnings target is linked PRIVATE, so a consumer sees it only as a link-only name: it has
# to be exported all the same, and carries nothing for the consumer's compile lines.
set_target_properties(akfilc_warnings PROPERTIES EXPORT_NAME warnings)
install(TARGETS akfilc_core akfilc_warnings EXPORT akfilcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
foreach(dir plant reference lifted estimation learning)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/akfilc/${dir}
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/akfilc COMPONENT development
          FILES_MATCHING PATTERN "*.hpp")
endforeach()
install(EXPORT akfilcTargets NAMESPACE akfilc:: DESTINATION ${AKFILC_CMAKE_INSTALL_DIR}
        COMPONENT development)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/akfilcConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/akfilcConfig.cmake
                              INSTALL_DESTINATION ${AKFILC_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/akfilcConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/akfilcConfig.cmake
              ${PROJECT_BINARY_DIR}/akfilcConfigVersion.cmake
        DESTINATION ${AKFILC_CMAKE_INSTALL_DIR} COMPONENT development)

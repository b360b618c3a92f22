# akfilc_cli: the command line shared by the six programs (getopt, numbers, --domain, usage
# errors with exit status 2, --help, --version).
# --version: the project's version and git revision, generated (version.cmake, included by the
# top-level CMakeLists.txt).
add_library(akfilc_cli STATIC cli.cpp)
target_include_directories(akfilc_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(akfilc_cli PRIVATE akfilc_warnings)
# default_dds_config(): the DDS settings akf-ilcd's shipped configurations name, in the tree and
# installed.
target_compile_definitions(akfilc_cli PRIVATE AKFILC_BUILD_TREE="${PROJECT_BINARY_DIR}"
  AKFILC_SOURCE_DDS_CONFIG="${PROJECT_SOURCE_DIR}/config/dds/loopback.xml"
  AKFILC_INSTALLED_DDS_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc/dds/loopback.xml")

add_executable(akf-ilc-sim akf_ilc_sim.cpp)
target_link_libraries(akf-ilc-sim PRIVATE akfilc_experiment akfilc_cli Threads::Threads
                      akfilc_warnings)
install(TARGETS akf-ilc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(TARGET akfilc_drive)
  add_executable(akf-ilc-drive-sim akf_ilc_drive_sim.cpp)
  target_link_libraries(akf-ilc-drive-sim PRIVATE akfilc_simulation akfilc_drive akfilc_cli
                        akfilc_warnings)
  target_compile_definitions(akf-ilc-drive-sim PRIVATE
    AKFILC_DEFAULT_DRIVE_SIM_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc/drive-sim.yaml")
  install(TARGETS akf-ilc-drive-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(TARGET akfilc_daemon)
  # main in akf_ilcd.cpp, its pieces in akfilcd/; the simulation only to assemble the simulated bus.
  add_executable(akf-ilcd akf_ilcd.cpp akfilcd/options.cpp akfilcd/log.cpp akfilcd/state.cpp
                 akfilcd/bus.cpp akfilcd/dds_link.cpp akfilcd/event_pump.cpp akfilcd/signals.cpp
                 akfilcd/summary.cpp)
  target_link_libraries(akf-ilcd PRIVATE akfilc_daemon akfilc_simulation akfilc_ops akfilc_service
                        akfilc_cli
                        spdlog::spdlog akfilc_warnings)
  target_compile_definitions(akf-ilcd PRIVATE AKFILC_VERSION="${PROJECT_VERSION}"
    AKFILC_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc/akf-ilcd.yaml")
  install(TARGETS akf-ilcd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# The operator tools over DDS: they need only the data model, not the controller or CAN.
if(TARGET akfilc_dds_tools)
  add_executable(akf-ilc-monitor akf_ilc_monitor.cpp monitor/options.cpp monitor/view.cpp
                 monitor/monitor.cpp)
  target_link_libraries(akf-ilc-monitor PRIVATE akfilc_dds_tools akfilc_cli Threads::Threads
                        akfilc_warnings)
  add_executable(akf-ilc-ctl akf_ilc_ctl.cpp)
  target_link_libraries(akf-ilc-ctl PRIVATE akfilc_dds_tools akfilc_cli akfilc_warnings)
  install(TARGETS akf-ilc-monitor akf-ilc-ctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# akf-ilc-exporter: the fleet as Prometheus metrics over HTTP (prometheus-cpp, Debian's
# prometheus-cpp-dev: its pull library brings the HTTP server, civetweb).
if(TARGET akfilc_dds_tools)
  find_package(prometheus-cpp REQUIRED CONFIG)  # 1.0 in Debian 12; no version file
  add_library(akfilc_exporter STATIC exporter/fleet.cpp exporter/metrics.cpp exporter/reader.cpp
              exporter/options.cpp)
  target_include_directories(akfilc_exporter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(akfilc_exporter PUBLIC akfilc_dds prometheus-cpp::core
                        PRIVATE akfilc_cli akfilc_warnings)
  add_executable(akf-ilc-exporter akf_ilc_exporter.cpp)
  target_link_libraries(akf-ilc-exporter PRIVATE akfilc_exporter prometheus-cpp::pull akfilc_cli
                        Threads::Threads akfilc_warnings)
  install(TARGETS akf-ilc-exporter RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

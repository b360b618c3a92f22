add_executable(akf-ilc-sim akf_ilc_sim.cpp)
target_link_libraries(akf-ilc-sim PRIVATE akfilc_experiment Threads::Threads akfilc_warnings)
install(TARGETS akf-ilc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(TARGET akfilc_drive)
  add_executable(akf-ilc-drive-sim akf_ilc_drive_sim.cpp)
  target_link_libraries(akf-ilc-drive-sim PRIVATE akfilc_drive akfilc_warnings)
  target_compile_definitions(akf-ilc-drive-sim PRIVATE
    AKFILC_DEFAULT_DRIVE_SIM_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc/drive-sim.yaml")
  install(TARGETS akf-ilc-drive-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(TARGET akfilc_daemon)
  add_executable(akf-ilcd akf_ilcd.cpp)
  target_link_libraries(akf-ilcd PRIVATE akfilc_daemon akfilc_ops akfilc_service spdlog::spdlog
                        akfilc_warnings)
  target_compile_definitions(akf-ilcd PRIVATE AKFILC_VERSION="${PROJECT_VERSION}"
    AKFILC_DEFAULT_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc/akf-ilcd.yaml")
  install(TARGETS akf-ilcd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# The operator tools over DDS: they need only the data model, not the controller or CAN.
if(TARGET akfilc_dds_tools)
  add_executable(akf-ilc-monitor akf_ilc_monitor.cpp)
  target_link_libraries(akf-ilc-monitor PRIVATE akfilc_dds_tools Threads::Threads akfilc_warnings)
  add_executable(akf-ilc-ctl akf_ilc_ctl.cpp)
  target_link_libraries(akf-ilc-ctl PRIVATE akfilc_dds_tools akfilc_warnings)
  install(TARGETS akf-ilc-monitor akf-ilc-ctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

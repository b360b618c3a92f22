# akfilc_simulation: what stands in for the machine. Scenarios from YAML (the plants of spec
# section 2 and the experiment's settings) and, with the CAN layer, the simulated drive node
# that runs those plants behind the CANopen protocol (akf-ilc-drive-sim, akf-ilcd's simulated
# bus). The controller's CANopen master (akfilc_drive) knows none of it.
add_library(akfilc_simulation scenario.cpp drive_sim_config.cpp object_dictionary.cpp)
add_library(akfilc::simulation ALIAS akfilc_simulation)
target_link_libraries(akfilc_simulation PUBLIC akfilc_core akfilc_config PRIVATE akfilc_warnings)
if(TARGET akfilc_can)
  target_sources(akfilc_simulation PRIVATE drive_sim.cpp drive_sim_file.cpp drive_sim_od.cpp sdo_server.cpp)
  target_link_libraries(akfilc_simulation PUBLIC akfilc_can)
endif()

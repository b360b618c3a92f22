# The drive protocol over a bus: the simulated drive node and the controller's CANopen master.
add_library(akfilc_drive drive_sim.cpp can_master.cpp)
add_library(akfilc::drive ALIAS akfilc_drive)
target_link_libraries(akfilc_drive PUBLIC akfilc_can akfilc_experiment PRIVATE akfilc_warnings)

# The folder layout is the architecture: one folder per concern.
#   akfilc_core        the mathematics (plant, reference, lifted, estimation, learning);
#                      no I/O beyond the reference CSV, no threads
#   akfilc_experiment  scenarios from YAML, the offline experiment runner, CSV output
#   akfilc_can         CAN frames and buses, the CANopen drive protocol (knows no maths)
#   akfilc_drive       the simulated drive node and the controller's CANopen master
#   akfilc_dds         the DDS data model (IDL), participant, topics and QoS (knows no controller)
#   akfilc_ops         the daemon's DDS side: status publisher thread and command server
add_library(akfilc_core
  plant/transfer_function.cpp
  plant/plant.cpp
  reference/reference.cpp
  lifted/arx_model.cpp
  estimation/parameter_filter.cpp
  estimation/state_filter.cpp
  estimation/predictor.cpp
  estimation/axis_estimator.cpp
  learning/riccati_solver.cpp
  learning/dense_solver.cpp
  learning/ilc_law.cpp
  learning/diagnostics.cpp
  learning/axis_learner.cpp
  learning/missing_samples.cpp
)
add_library(akfilc::core ALIAS akfilc_core)
target_include_directories(akfilc_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(akfilc_core PUBLIC Eigen3::Eigen PRIVATE akfilc_warnings)

add_subdirectory(config)
add_subdirectory(persistence)
add_subdirectory(experiment)
add_subdirectory(dds)
if(AKFILC_BUILD_CAN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/can/CMakeLists.txt)
  add_subdirectory(can)
endif()
if(TARGET akfilc_can)
  add_subdirectory(drive)
  add_subdirectory(daemon)
  add_subdirectory(service)
  add_subdirectory(ops)
endif()
add_subdirectory(apps)

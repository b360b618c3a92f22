# The folder layout is the architecture: one folder per concern.
#   akfilc_core        the mathematics (plant, reference, lifted, estimation, learning);
#                      no I/O beyond the reference CSV, no threads
#   akfilc_simulation  scenarios from YAML and the simulated drive node (the stand-in machine)
#   akfilc_experiment  the offline experiment runner and its CSV output (never on the floor)
#   akfilc_can         CAN frames and buses, the CANopen drive protocol (knows no maths)
#   akfilc_drive       the controller's CANopen master (links the CAN layer only)
#   akfilc_runtime     real-time set-up and the loop's clock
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
  estimation/model_guard.cpp
  estimation/structure_check.cpp
  estimation/predictor_state.cpp
  estimation/axis_estimator.cpp
  estimation/filter_snapshot.cpp
  learning/riccati_solver.cpp
  learning/dense_solver.cpp
  learning/ilc_law.cpp
  learning/diagnostics.cpp
  learning/learning_bandwidth.cpp
  learning/axis_learner.cpp
  learning/missing_samples.cpp
  learning/trial_learning.cpp
  learning/within_trial.cpp
  learning/candidate_tracking.cpp
)
add_library(akfilc::core ALIAS akfilc_core)
target_include_directories(akfilc_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(akfilc_core PUBLIC Eigen3::Eigen PRIVATE akfilc_warnings)

add_subdirectory(config)
add_subdirectory(persistence)
add_subdirectory(runtime)
add_subdirectory(dds)
if(AKFILC_BUILD_CAN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/can/CMakeLists.txt)
  add_subdirectory(can)
endif()
# After can/: the simulated drive node joins akfilc_simulation only where the CAN layer is built.
add_subdirectory(simulation)
add_subdirectory(experiment)
if(TARGET akfilc_can)
  add_subdirectory(drive)
  add_subdirectory(daemon)
  add_subdirectory(service)
  add_subdirectory(ops)
endif()
add_subdirectory(apps)

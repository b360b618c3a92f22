# akfilc_experiment: the offline experiment (runner, CSV report) over the simulation's scenarios.
add_library(akfilc_experiment runner.cpp report.cpp)
add_library(akfilc::experiment ALIAS akfilc_experiment)
target_link_libraries(akfilc_experiment PUBLIC akfilc_core akfilc_simulation PRIVATE
                      akfilc_warnings)

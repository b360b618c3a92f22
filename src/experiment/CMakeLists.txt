add_library(akfilc_experiment scenario.cpp runner.cpp report.cpp)
add_library(akfilc::experiment ALIAS akfilc_experiment)
target_link_libraries(akfilc_experiment PUBLIC akfilc_core akfilc_config PRIVATE akfilc_warnings)

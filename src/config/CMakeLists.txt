# Strict YAML reading shared by the experiment's scenarios and the daemon's configuration.
add_library(akfilc_config yaml_reader.cpp)
add_library(akfilc::config ALIAS akfilc_config)
target_include_directories(akfilc_config PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(akfilc_config PUBLIC yaml-cpp PRIVATE akfilc_warnings)

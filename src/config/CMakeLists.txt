# Strict YAML reading shared by the simulation's scenarios and the daemon's configuration, and
# the settings blocks both files contain (the core's filter, predictor and divergence settings).
add_library(akfilc_config yaml_reader.cpp placeholders.cpp settings_blocks.cpp)
add_library(akfilc::config ALIAS akfilc_config)
target_include_directories(akfilc_config PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(akfilc_config PUBLIC yaml-cpp akfilc_core PRIVATE akfilc_warnings)

# akfilc_runtime: real-time set-up and the loop's clock (no maths, no bus).
add_library(akfilc_runtime STATIC realtime.cpp)
add_library(akfilc::runtime ALIAS akfilc_runtime)
target_include_directories(akfilc_runtime PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(akfilc_runtime PUBLIC Threads::Threads PRIVATE akfilc_warnings)

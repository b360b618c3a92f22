# akfilc_ops: the daemon's DDS thread (status publisher and command server).
add_library(akfilc_ops status_service.cpp)
target_link_libraries(akfilc_ops PUBLIC akfilc_daemon akfilc_dds PRIVATE spdlog::spdlog
                      akfilc_warnings)

# akfilc_command_gate: what stands between an operator's command and the controller (validation,
# de-duplication, rate limit, log throttle), without DDS, so that it is tested without a domain.
add_library(akfilc_command_gate command_gate.cpp)
target_link_libraries(akfilc_command_gate PUBLIC akfilc_daemon PRIVATE spdlog::spdlog
                      akfilc_warnings)

# akfilc_ops: the daemon's DDS thread (status publisher and command server).
add_library(akfilc_ops status_service.cpp samples.cpp)
target_link_libraries(akfilc_ops PUBLIC akfilc_command_gate akfilc_daemon akfilc_dds PRIVATE
                      spdlog::spdlog akfilc_warnings)

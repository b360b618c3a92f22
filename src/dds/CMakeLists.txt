# akfilc_dds: the IDL types (compiled to C by idlc), the participant, topics and QoS. The
# generated C is compiled into this library alone (linked PRIVATE), its header exported.
idlc_generate(TARGET akfilc_dds_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/akfilc.idl)
add_library(akfilc_dds domain.cpp)
target_link_libraries(akfilc_dds PUBLIC CycloneDDS::ddsc PRIVATE akfilc_dds_idl akfilc_warnings)
target_include_directories(akfilc_dds PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
# The IDL is the interface for other monitors: shipped with the docs.
install(FILES akfilc.idl DESTINATION ${CMAKE_INSTALL_DATADIR}/akf-ilc/idl)

# akfilc_dds_tools: the operator tools' side (akf-ilc-monitor, akf-ilc-ctl, tests/ops): sending a
# command and waiting for its reply, samples as JSON lines, the convergence chart. Kept out of
# akfilc_dds so that the daemon links none of it. nlohmann_json (header-only, Debian
# nlohmann-json3-dev) writes the JSON: escaping, NaN as null and invalid UTF-8 done right.
find_package(nlohmann_json 3.2 REQUIRED)
add_library(akfilc_dds_tools client.cpp json.cpp convergence_plot.cpp)
target_link_libraries(akfilc_dds_tools PUBLIC akfilc_dds PRIVATE nlohmann_json::nlohmann_json
                      akfilc_warnings)

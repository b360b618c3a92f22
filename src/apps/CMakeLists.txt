add_executable(akf-ilc-sim akf_ilc_sim.cpp)
target_link_libraries(akf-ilc-sim PRIVATE akfilc_experiment Threads::Threads akfilc_warnings)
install(TARGETS akf-ilc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# A controller of someone else's that embeds the learning core, built against an installed
# akf-ilc (tests/sdk/sdk_test.sh configures it with CMAKE_PREFIX_PATH set to the install).
cmake_minimum_required(VERSION 3.25)
project(akfilc_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(akfilc 0.1 REQUIRED)
add_executable(learn_ten_trials learn_ten_trials.cpp)
target_link_libraries(learn_ten_trials PRIVATE akfilc::core)

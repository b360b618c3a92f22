cmake_minimum_required(VERSION 3.25)
project(akf-ilc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Norm-optimal ILC with adaptive Kalman filtering for a machining gantry")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AKFILC_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(AKFILC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AKFILC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(AKFILC_BUILD_CAN "Build the CAN layer" ON)

# Warnings for the project's own targets only (not for Eigen or generated code).
add_library(akfilc_warnings INTERFACE)
# GCC 12 reports a false -Wrestrict inside std::string assignment at -O2 (GCC bug 105329).
target_compile_options(akfilc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
                       $<$<BOOL:${AKFILC_WERROR}>:-Werror>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

include(GNUInstallDirs)

add_subdirectory(src)
add_subdirectory(systemd)

if(AKFILC_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# --- Installation and Debian package (tools/package/, tools/test-package) ---------------------
# Kept last: the install rules of the configuration and documentation, then CPack's DEB
# generator over everything installed above. Build the package from a folder configured with
# -DCMAKE_INSTALL_PREFIX=/usr (its configuration then lands in /etc/akf-ilc, and akf-ilcd's
# compiled-in default is /etc/akf-ilc/akf-ilcd.yaml): see tools/package/Packaging.cmake.
include(tools/package/Install.cmake)
include(tools/package/Packaging.cmake)
# --- end installation and Debian package -------------------------------------------------------

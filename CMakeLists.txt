cmake_minimum_required(VERSION 3.25)
project(akf-ilc VERSION 0.1.0 LANGUAGES C CXX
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
option(AKFILC_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang only; tools/fuzz)" OFF)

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
# Cyclone DDS (C API): status and commands. Its config brings idlc_generate, which emits C (hence
# LANGUAGES C above).
find_package(CycloneDDS 0.10 REQUIRED CONFIG)

include(GNUInstallDirs)

# --- Sanitizers (AKFILC_SANITIZE; tools/sanitize builds build-asan/ and build-tsan/) ----------
# "address,undefined" or "thread": every target of the build folder is compiled and linked with
# it, so that the whole suite runs under it. UB aborts (no recovery), so that a test fails on it.
# -g1: line tables and function names, all that the reports print, and a quarter less compile
# time than -g. AKFILC_SANITIZED tells the tests (tests/support/sanitizer.hpp) to skip what is
# meaningless under a sanitizer, e.g. counting allocations.
set(AKFILC_SANITIZE "" CACHE STRING "Sanitizers for the whole build: address,undefined or thread")
if(AKFILC_SANITIZE)
  add_compile_options(-fsanitize=${AKFILC_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=${AKFILC_SANITIZE})
  add_compile_definitions(AKFILC_SANITIZED=1)
endif()
# --- end sanitizers -----------------------------------------------------------------------------

# --- Fuzzing (AKFILC_BUILD_FUZZERS; tools/fuzz configures it in build-fuzz/) ------------------
# libFuzzer only sees coverage in code compiled with -fsanitize-coverage, so every target of
# this build, the libraries the fuzz targets link included, is compiled with fuzzer-no-link
# instrumentation plus ASan and UBSan; tests/fuzz links the targets with -fsanitize=fuzzer. UB
# aborts (no recovery) so that libFuzzer records it as a crash, and libstdc++'s assertions turn
# out-of-range operator[] into crashes too. Meant for a build folder of its own: every program
# of such a build is instrumented, and slower for it.
if(AKFILC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AKFILC_BUILD_FUZZERS needs clang (-DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  # C and C++ alike where clang compiles them (tools/fuzz sets clang-14 for both).
  set(akfilc_fuzz_flags -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                        -fno-omit-frame-pointer -g1)
  add_compile_options("$<$<COMPILE_LANG_AND_ID:CXX,Clang>:${akfilc_fuzz_flags}>"
                      "$<$<COMPILE_LANG_AND_ID:C,Clang>:${akfilc_fuzz_flags}>")
  add_compile_definitions(_GLIBCXX_ASSERTIONS)
  add_link_options(-fsanitize=address,undefined)
endif()
# --- end fuzzing -------------------------------------------------------------------------------

include(src/apps/version.cmake)  # AKFILC_GIT_REVISION, for --version
add_subdirectory(src)
add_subdirectory(systemd)
add_subdirectory(share)  # man pages, bash completion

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
include(tools/package/Library.cmake)  # the embeddable core: find_package(akfilc)
include(tools/package/Packaging.cmake)
# --- end installation and Debian package -------------------------------------------------------

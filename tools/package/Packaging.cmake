# The Debian package akf-ilc, built by CPack's DEB generator from the install rules (the
# programs, tools/package/Install.cmake, systemd/CMakeLists.txt). Included at the end of the
# top-level CMakeLists.txt.
#
# Build it from a build folder of its own configured for /usr (the prefix decides the paths
# compiled into the programs, e.g. akf-ilcd's default configuration /etc/akf-ilc/akf-ilcd.yaml):
#
#   cmake -S . -B build-package -DCMAKE_INSTALL_PREFIX=/usr \
#         -DAKFILC_BUILD_TESTS=OFF -DAKFILC_BUILD_BENCHMARKS=OFF
#   cmake --build build-package -j"$(nproc)"
#   cpack --config build-package/CPackConfig.cmake -G DEB -B build-package/package
#
# tools/test-package does exactly that, then installs, upgrades, removes and purges the package
# and checks each step. The package refuses to be built from a folder with another prefix
# (tools/package/pre-build.cmake.in).
#
# Maintainer scripts (tools/package/): postinst creates the system user akf-ilc and
# /var/lib/akf-ilc and registers the unit without enabling or starting it; prerm stops the
# daemon on remove; postrm keeps the learned state on remove and deletes it on purge. Every
# file under /etc is a conffile.

set(AKFILC_PACKAGE_MAINTAINER "akf-ilc maintainers <akf-ilc@example.org>"
    CACHE STRING "Maintainer field of the Debian package (Name <email>)")
set(AKFILC_PACKAGE_RELEASE "1" CACHE STRING "Debian revision of the package (version-REVISION)")

if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(STATUS "akf-ilc package: cpack -G DEB needs a build folder configured with "
                 "-DCMAKE_INSTALL_PREFIX=/usr (this one has ${CMAKE_INSTALL_PREFIX}); "
                 "see tools/package/Packaging.cmake")
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME ${PROJECT_NAME})
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "akf-ilc")
set(CPACK_PACKAGE_CONTACT "${AKFILC_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "real-time iterative learning motion controller with adaptive Kalman filtering")
# One string (string(CONCAT)): set() would join the pieces with ";". CPack wraps it and writes
# the blank line as Debian's " .".
string(CONCAT CPACK_PACKAGE_DESCRIPTION
    "akf-ilcd drives the axes of a machining gantry over CANopen (CiA 301/402 on SocketCAN)\n"
    "trial after trial and learns the input that tracks the trajectory while the machine\n"
    "changes underneath: norm-optimal ILC whose model of each axis is kept current by an\n"
    "adaptive Kalman filter. It runs as the system user akf-ilc under systemd (akf-ilcd.service,\n"
    "not enabled on install: edit /etc/akf-ilc/akf-ilcd.yaml first) and persists its learned\n"
    "state in /var/lib/akf-ilc.\n"
    "\n"
    "Also: akf-ilc-sim, the offline experiment, and akf-ilc-drive-sim, simulated CiA 402\n"
    "drives for vcan; and the learning core as a static library with its headers and a CMake\n"
    "package (find_package(akfilc), target akfilc::core) for embedding in another controller.")
# Install layout: /usr for the programs and documentation; the absolute destinations (/etc,
# the unit directory) are staged as they are.
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)

set(CPACK_DEBIAN_PACKAGE_NAME ${PROJECT_NAME})
set(CPACK_DEBIAN_PACKAGE_RELEASE ${AKFILC_PACKAGE_RELEASE})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)   # akf-ilc_0.1.0-1_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Shared-library dependencies (libc, libstdc++, yaml-cpp, fmt, Cyclone DDS, libsystemd, ...)
# come from dpkg-shlibdeps (dpkg-dev, and file to find the ELF files: tools/install-deps).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# adduser: postinst creates the user with it. systemd is not required: the programs run without
# it (containers, by hand), and the scripts use it only when it is the running init.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "can-utils")

# Control files: the maintainer scripts as they are in the source tree, and the conffiles list
# that the pre-build script writes from the staged /etc. Strict permissions: 0755 scripts, 0644
# conffiles, whatever the checkout's modes.
set(AKFILC_PACKAGE_CONFFILES "${PROJECT_BINARY_DIR}/tools/package/conffiles")
configure_file(${CMAKE_CURRENT_LIST_DIR}/pre-build.cmake.in
               ${PROJECT_BINARY_DIR}/tools/package/pre-build.cmake @ONLY)
set(CPACK_PRE_BUILD_SCRIPTS ${PROJECT_BINARY_DIR}/tools/package/pre-build.cmake)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_CURRENT_LIST_DIR}/postinst
    ${CMAKE_CURRENT_LIST_DIR}/prerm
    ${CMAKE_CURRENT_LIST_DIR}/postrm
    ${AKFILC_PACKAGE_CONFFILES})
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)

# `make package_source`: the sources without build folders, outputs and git metadata.
set(CPACK_SOURCE_GENERATOR TGZ)
set(CPACK_SOURCE_IGNORE_FILES "/\\\\.git/" "/build[^/]*/" "/out/" "/\\\\.cache/" "__pycache__")

include(CPack)

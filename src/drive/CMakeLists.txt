# akfilc_drive: the controller's CANopen master over a bus. On the production floor: it links the
# CAN layer only, never the simulation or the offline experiment (tests/architecture checks it).
add_library(akfilc_drive can_master.cpp sdo_client.cpp sdo_failure.cpp commissioning.cpp
  eds.cpp homing.cpp)
add_library(akfilc::drive ALIAS akfilc_drive)
# EDS files are INI: Debian's inih reads the syntax (libinih-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
target_link_libraries(akfilc_drive PUBLIC akfilc_can PRIVATE PkgConfig::INIH akfilc_warnings)

# --- akfilc_service: akf-ilcd under systemd (sd_notify: READY, STATUS, WATCHDOG, STOPPING;
# whether stderr is the journal) ---
# libsystemd writes the protocol (sd_notify, sd_watchdog_enabled); Debian's libsystemd-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

add_library(akfilc_service STATIC notifier.cpp status.cpp journal.cpp)
add_library(akfilc::service ALIAS akfilc_service)
target_link_libraries(akfilc_service PUBLIC akfilc_daemon PRIVATE PkgConfig::LIBSYSTEMD
                      akfilc_warnings)

# The systemd unit of akf-ilcd: configured with the install paths, installed where systemd looks
# for a package's units (Debian: /usr/lib/systemd/system, with CMAKE_INSTALL_PREFIX=/usr).
set(AKFILC_SYSTEMD_UNIT_DIR "${CMAKE_INSTALL_PREFIX}/lib/systemd/system"
    CACHE PATH "Where the systemd unit akf-ilcd.service is installed")

configure_file(akf-ilcd.service.in ${PROJECT_BINARY_DIR}/systemd/akf-ilcd.service @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/systemd/akf-ilcd.service
        DESTINATION ${AKFILC_SYSTEMD_UNIT_DIR})

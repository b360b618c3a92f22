# What `cmake --install` (and therefore the Debian package) puts where, besides the programs
# (src/apps/CMakeLists.txt installs every one it builds, into CMAKE_INSTALL_BINDIR) and the
# systemd unit (systemd/CMakeLists.txt, AKFILC_SYSTEMD_UNIT_DIR), the man pages and the bash
# completion (share/CMakeLists.txt: MANDIR/man1/*.1.gz, DATADIR/bash-completion/completions/).
# Included at the end of the top-level CMakeLists.txt.
#
#   ${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc/       the configuration the programs read by default
#     akf-ilcd.yaml          config/hardware-example.yaml (akf-ilcd's AKFILC_DEFAULT_CONFIG)
#     drive-sim.yaml         config/drive-sim.yaml (akf-ilc-drive-sim's default)
#     scenarios/*.yaml       config/scenarios/: drive-sim.yaml names scenarios/paper.yaml relative
#                            to itself, so the scenarios must sit next to it
#     dds/*.xml              config/dds/*.xml, the DDS (Cyclone) configuration, when there is one
#   ${CMAKE_INSTALL_DOCDIR}/                        README.md
#   ${CMAKE_INSTALL_DOCDIR}/docs/                   docs/*.md, every page the README links to
#   ${CMAKE_INSTALL_DOCDIR}/examples/               every shipped configuration, untouched
#                                                   (config/*.yaml, scenarios/, dds/, *.csv): the
#                                                   pristine copies to diff /etc/akf-ilc against
#
# The configuration goes to the full SYSCONFDIR, the directory compiled into the programs as
# their default: GNUInstallDirs keeps CMAKE_INSTALL_SYSCONFDIR at "etc" for every prefix, but
# maps the full one to /etc for the prefix /usr (the package build, so not /usr/etc) and to
# <prefix>/etc otherwise (/usr/local/etc by default). <prefix>/etc is given as a relative
# destination, so it follows `cmake --install --prefix X` like the programs do; /etc is
# absolute: `DESTDIR=... cmake --install` and CPack's staging relocate it, --prefix does not.
# The path compiled into the programs is always the configure-time one: configure with the
# prefix you install to.

if(CMAKE_INSTALL_FULL_SYSCONFDIR STREQUAL "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}")
  # <prefix>/etc (/usr/local/etc, /opt/akf-ilc/etc): relative, so it follows --prefix too.
  set(AKFILC_CONFIG_INSTALL_DIR "${CMAKE_INSTALL_SYSCONFDIR}/akf-ilc")
else()
  # /etc for the prefix /usr (the package), or an absolute CMAKE_INSTALL_SYSCONFDIR.
  set(AKFILC_CONFIG_INSTALL_DIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/akf-ilc")
endif()

install(FILES ${PROJECT_SOURCE_DIR}/config/hardware-example.yaml
        DESTINATION ${AKFILC_CONFIG_INSTALL_DIR} RENAME akf-ilcd.yaml)
install(FILES ${PROJECT_SOURCE_DIR}/config/drive-sim.yaml
        DESTINATION ${AKFILC_CONFIG_INSTALL_DIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/scenarios/
        DESTINATION ${AKFILC_CONFIG_INSTALL_DIR}/scenarios FILES_MATCHING PATTERN "*.yaml")
# The DDS configuration (config/dds/*.xml) may not exist yet: OPTIONAL keeps the install going
# without it, and install(DIRECTORY) lists the folder at install time, so a file added later is
# installed without re-running cmake.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/dds/
        DESTINATION ${AKFILC_CONFIG_INSTALL_DIR}/dds OPTIONAL
        FILES_MATCHING PATTERN "*.xml")
# The simulated drive's electronic data sheet (CiA 306), for axes[].eds.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/eds/
        DESTINATION ${AKFILC_CONFIG_INSTALL_DIR}/eds FILES_MATCHING PATTERN "*.eds")

# The README and the pages it links to, in the repository's layout (README.md beside docs/), so
# that its relative links (docs/daemon.md#lifecycle, ...) and the pages' links to each other
# resolve in the installed copy too. install(DIRECTORY) lists docs/ at install time: a page added
# later is installed without touching this rule.
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs
        FILES_MATCHING PATTERN "*.md")
# The examples keep the repository's layout, so their relative paths (scenario files, CSV
# references, DDS files, all relative to the YAML file) still resolve there.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples
        FILES_MATCHING PATTERN "*.yaml" PATTERN "*.xml" PATTERN "*.csv" PATTERN "*.eds")


# CPack: `cpack -G DEB` in a build folder (or `cpack --preset release`) makes
# drivelined_<version>_<arch>.deb from the install rules in cmake/install.cmake.
# Library dependencies come from dpkg-shlibdeps (package dpkg-dev) reading the binaries, so they
# follow whatever the build linked; the maintainer scripts are in packaging/debian/.
set(CPACK_PACKAGE_NAME "drivelined")
set(CPACK_PACKAGE_VENDOR "drivelined developers")
set(CPACK_PACKAGE_CONTACT "drivelined developers <drivelined@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "real-time driveline shuffle and clunk analysis daemon for CAN")
set(CPACK_PACKAGE_DESCRIPTION
  "drivelined reads a vehicle CAN bus over SocketCAN (or replays candump logs), detects tip-in\n\
and tip-out events, estimates driveline shuffle frequency and damping, lash and ISO 2631-1\n\
VDV per gear, and publishes the reduced-order-model parameters back onto the bus in\n\
CRC-protected frames. Includes the driveline command-line tool, DBC files, systemd units\n\
(drivelined.service, vcan@.service) and a bundled recording.")
set(CPACK_PACKAGING_INSTALL_PREFIX "${CMAKE_INSTALL_PREFIX}")
set(CPACK_STRIP_FILES ON)

set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # drivelined_0.1.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION "utils")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# procps: /bin/kill for ExecReload. iproute2: /sbin/ip for vcan@.service. can-utils: candump,
# canplayer, cansend for bench replays and looking at the bus.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "procps")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "iproute2")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "can-utils")

# Every file under /etc is a conffile: an upgrade keeps a user's edits (or asks).
list(JOIN DRIVELINE_ETC_FILES "\n" _conffiles)
file(CONFIGURE OUTPUT "${CMAKE_BINARY_DIR}/install/debian/conffiles" CONTENT "${_conffiles}\n" @ONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  "${CMAKE_BINARY_DIR}/install/debian/conffiles"
  "${CMAKE_SOURCE_DIR}/packaging/debian/postinst"
  "${CMAKE_SOURCE_DIR}/packaging/debian/prerm"
  "${CMAKE_SOURCE_DIR}/packaging/debian/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(CPACK_GENERATOR "DEB")
include(CPack)

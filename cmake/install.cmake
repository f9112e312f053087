# Install rules: drivelined laid out like a Debian package (README "Install").
#
#   /usr/bin/drivelined, /usr/bin/driveline
#   /etc/drivelined/*.yaml                       conffiles in the .deb
#   /usr/share/drivelined/dbc/*.dbc
#   /usr/share/drivelined/recordings/mixed_drive.{log.xz,truth.json}
#   /lib/systemd/system/{drivelined,vcan@}.service   (pkg-config systemd: systemdsystemunitdir)
#   /usr/share/doc/drivelined/README.md
#
# The prefix defaults to /usr, not /usr/local: the daemon is deployed as a system service and its
# unit names /usr/bin and /etc. The units and configs embed the paths chosen at configure time, so
# pick another prefix with -DCMAKE_INSTALL_PREFIX when configuring and stage with DESTDIR; a
# `cmake --install --prefix` given later moves the binaries but not the paths inside the files.
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX "/usr" CACHE PATH "Install prefix" FORCE)
endif()
include(GNUInstallDirs)

set(DRIVELINE_CONFDIR "${CMAKE_INSTALL_FULL_SYSCONFDIR}/drivelined")
set(DRIVELINE_DATADIR "${CMAKE_INSTALL_FULL_DATADIR}/drivelined")
set(DRIVELINE_DOCDIR "${CMAKE_INSTALL_FULL_DOCDIR}")

# Debian 12 keeps units in /lib/systemd/system (not /usr/lib): ask systemd.pc rather than guess.
# A prefix other than /usr gets <prefix>/lib/systemd/system, which systemd also searches.
if(NOT DEFINED DRIVELINE_SYSTEMD_UNITDIR)
  set(DRIVELINE_SYSTEMD_UNITDIR "${CMAKE_INSTALL_PREFIX}/lib/systemd/system")
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    pkg_get_variable(_systemd_unitdir systemd systemdsystemunitdir)
    if(_systemd_unitdir)
      set(DRIVELINE_SYSTEMD_UNITDIR "${_systemd_unitdir}")
    endif()
  endif()
endif()

install(TARGETS drivelined driveline_cli RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")

# The configs name files beside them (`analyzer: analyzer.yaml`) and the DBCs as ../dbc/, which
# does not exist under /etc: point those at the installed DBC folder. A relative path left
# climbing out of /etc/drivelined would fail only on the vehicle, so it fails the configure here.
set(DRIVELINE_ETC_FILES)
file(GLOB _configs CONFIGURE_DEPENDS
  "${CMAKE_SOURCE_DIR}/config/analyzer.yaml"
  "${CMAKE_SOURCE_DIR}/config/vehicle.yaml"
  "${CMAKE_SOURCE_DIR}/config/drivelined.yaml")  # drivelined.yaml: installed once it exists
foreach(_src IN LISTS _configs)
  get_filename_component(_name "${_src}" NAME)
  file(READ "${_src}" _text)
  string(REGEX REPLACE "\\.\\./dbc/([^ \n]*)( *#[^\n]*)?" "${DRIVELINE_DATADIR}/dbc/\\1  # the installed DBC folder"
         _text "${_text}")
  string(FIND "${_text}" "../" _climb)
  if(NOT _climb EQUAL -1)
    message(FATAL_ERROR "${_src}: a relative path with ../ that cannot resolve from ${DRIVELINE_CONFDIR}")
  endif()
  set(_out "${CMAKE_BINARY_DIR}/install/etc/${_name}")
  file(CONFIGURE OUTPUT "${_out}" CONTENT "${_text}" @ONLY)
  install(FILES "${_out}" DESTINATION "${DRIVELINE_CONFDIR}")
  list(APPEND DRIVELINE_ETC_FILES "${DRIVELINE_CONFDIR}/${_name}")
endforeach()

file(GLOB _dbcs CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/dbc/*.dbc")
install(FILES ${_dbcs} DESTINATION "${DRIVELINE_DATADIR}/dbc")
install(FILES "${CMAKE_SOURCE_DIR}/data/recordings/mixed_drive.log.xz"
              "${CMAKE_SOURCE_DIR}/data/recordings/mixed_drive.truth.json"
        DESTINATION "${DRIVELINE_DATADIR}/recordings")
install(FILES "${CMAKE_SOURCE_DIR}/README.md" DESTINATION "${CMAKE_INSTALL_DOCDIR}")

foreach(_unit drivelined.service vcan@.service)
  configure_file("${CMAKE_SOURCE_DIR}/systemd/${_unit}.in" "${CMAKE_BINARY_DIR}/install/systemd/${_unit}" @ONLY)
  install(FILES "${CMAKE_BINARY_DIR}/install/systemd/${_unit}" DESTINATION "${DRIVELINE_SYSTEMD_UNITDIR}")
endforeach()

# Packaging tests (shell): the install tree, both systemd units under `systemd-analyze verify`,
# and the .deb. Label `packaging` for the first two (2.5 s together); `package` for the .deb test,
# which runs cpack and dpkg (16 s on 2 idle cores, 58 s beside an LTO build), so CI can choose it: `ctest -L '^package$'` or
# `-LE '^package$'` (a label is a regular expression: bare `-L package` also matches packaging).
set(_here "${CMAKE_CURRENT_SOURCE_DIR}")
set(_work "${CMAKE_CURRENT_BINARY_DIR}")
# The folders cmake/install.cmake chose, so the scripts check what this build installs.
set(_dirs "DL_PREFIX=${CMAKE_INSTALL_PREFIX}" "DL_BINDIR=${CMAKE_INSTALL_FULL_BINDIR}" "DL_CONFDIR=${DRIVELINE_CONFDIR}"
          "DL_DATADIR=${DRIVELINE_DATADIR}" "DL_UNITDIR=${DRIVELINE_SYSTEMD_UNITDIR}")

add_test(NAME "packaging: cmake --install lays out the FHS tree and its units verify"
  COMMAND "${_here}/test_install.sh" "${CMAKE_BINARY_DIR}" "${_work}/stage")
set_tests_properties("packaging: cmake --install lays out the FHS tree and its units verify" PROPERTIES
  LABELS packaging FIXTURES_SETUP staged_root RESOURCE_LOCK packaging_stage ENVIRONMENT "${_dirs}")

add_test(NAME "packaging: verify rejects a unit with a deliberate error"
  COMMAND "${_here}/test_broken_units.sh" "${_work}/stage")
set_tests_properties("packaging: verify rejects a unit with a deliberate error" PROPERTIES
  LABELS packaging FIXTURES_REQUIRED staged_root RESOURCE_LOCK packaging_stage ENVIRONMENT "${_dirs}")

add_test(NAME "packaging: the .deb installs into a scratch root and runs"
  COMMAND "${_here}/test_deb.sh" "${CMAKE_BINARY_DIR}" "${_work}/deb" "${PROJECT_VERSION}")
set_tests_properties("packaging: the .deb installs into a scratch root and runs" PROPERTIES
  LABELS package TIMEOUT 600 RESOURCE_LOCK packaging_stage ENVIRONMENT "${_dirs}")

# Unit and integration tests: one Catch2 (v2) executable per folder, each test case a CTest test.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(driveline_catch_main OBJECT catch_main.cpp)
target_link_libraries(driveline_catch_main PUBLIC Catch2::Catch2)

# A counting global operator new for the executables whose tests assert "allocates nothing".
add_library(driveline_counting_new OBJECT common/counting_new.cpp)
target_include_directories(driveline_counting_new PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/common")
target_link_libraries(driveline_counting_new PRIVATE driveline_warnings)

# driveline_test(NAME folder): builds tests/<folder>/*.cpp into test_<folder>.
function(driveline_test folder)
  file(GLOB test_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp")
  if(NOT test_sources)
    return()
  endif()
  add_executable(test_${folder} ${test_sources} $<TARGET_OBJECTS:driveline_catch_main>)
  target_link_libraries(test_${folder} PRIVATE driveline Catch2::Catch2 driveline_warnings ${ARGN})
  target_include_directories(test_${folder} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/common")
  target_compile_definitions(test_${folder} PRIVATE
    DRIVELINE_SHARED_DIR="${DRIVELINE_SHARED_DIR}"
    DRIVELINE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    DRIVELINE_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  set_target_properties(test_${folder} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")
  # -w NoTests: a CTest entry whose name matches no test case fails instead of passing empty (a
  # ';' in a test name splits it into two such entries: CMake's list separator).
  catch_discover_tests(test_${folder} TEST_PREFIX "${folder}: " WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}"
                       EXTRA_ARGS -w NoTests)
endfunction()

driveline_test(arch)
driveline_test(can)
driveline_test(rt)
driveline_test(dsp)
driveline_test(detect driveline_counting_new)
driveline_test(estimate)
driveline_test(pipeline driveline_counting_new)
driveline_test(twin driveline_counting_new)
# The bundled recordings and truth files are what the twin makes now (a shell test: the sim CLI).
# Label bitexact: byte for byte, so only where they were made (x86-64, GCC); the arm64 run skips it.
add_test(NAME "twin: the bundled recordings and truths are what tools/twin/make_recordings.sh makes"
         COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/twin/bundled_recordings.sh" $<TARGET_FILE:driveline_cli>
                 "${CMAKE_SOURCE_DIR}")
set_tests_properties("twin: the bundled recordings and truths are what tools/twin/make_recordings.sh makes"
                     PROPERTIES TIMEOUT 600 LABELS bitexact)
driveline_test(explain)
# The explainer's proof on concealed effects: minutes of twin replays, so not under ASan (its preset
# turns DRIVELINE_PROOF_TESTS off; the explain library's own tests still run there).
if(DRIVELINE_PROOF_TESTS)
  driveline_test(explain_proof)
endif()
driveline_test(cli)
driveline_test(report driveline_report)
# The run report in a real browser (issue 11): Debian's chromium driven by playwright-core
# (tools/report/package.json), network blocked. Skipped (exit 77) only when chromium is absent;
# CI installs it (tools/setup.sh). Each runs `driveline analyze`: build driveline_cli first.
find_program(DRIVELINE_NODE node)
foreach(case rough_g4_73 road_g4_73 hour daemon)
  if(case STREQUAL "hour")
    set(name "report: browser, an hour-long recording (< 10 MB, render time printed)")
    set(what --hour)
  elseif(case STREQUAL "daemon")  # drivelined --report of a lossless replay: build drivelined too
    set(name "report: browser, drivelined --report of rough_g4_73")
    set(what --daemon $<TARGET_FILE:drivelined> --case rough_g4_73)
  else()
    set(name "report: browser, ${case}")
    set(what --case ${case})
  endif()
  if(DRIVELINE_NODE)
    add_test(NAME "${name}" COMMAND "${DRIVELINE_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/report/browser_test.mjs" --bin
                                    $<TARGET_FILE:driveline_cli> --source "${CMAKE_SOURCE_DIR}" ${what})
  else()
    add_test(NAME "${name}" COMMAND sh -c "echo 'SKIP: node is not installed (Debian nodejs)'; exit 77")
  endif()
  set_tests_properties("${name}" PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()
# The explain report in the same browser: a found stiffness asymmetry and the negative control, each
# one `driveline explain` with its search (10-20 s).
foreach(case asymmetry control)
  set(name "report: browser, explain report (${case})")
  if(DRIVELINE_NODE)
    add_test(NAME "${name}" COMMAND "${DRIVELINE_NODE}" "${CMAKE_CURRENT_SOURCE_DIR}/report/explain_browser_test.mjs"
                                    --bin $<TARGET_FILE:driveline_cli> --source "${CMAKE_SOURCE_DIR}" --case ${case})
  else()
    add_test(NAME "${name}" COMMAND sh -c "echo 'SKIP: node is not installed (Debian nodejs)'; exit 77")
  endif()
  set_tests_properties("${name}" PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()
driveline_test(rom driveline_counting_new)
driveline_test(daemon drivelined_core driveline_counting_new)

# Install tree, systemd units and the .deb (shell tests; labels packaging and package).
add_subdirectory(packaging)

# Tests that boot a Debian kernel under qemu for a real SocketCAN stack (see tests/vm/README.md).
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/vm/CMakeLists.txt")
  add_subdirectory(vm)
endif()

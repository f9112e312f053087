# drivelined, the daemon: wires SocketCAN (or a log) -> ring -> pipeline -> publisher.
# The daemon is where threads live: the frame ring (lib/rt's generic ring bound to CAN frames)
# and the SocketCAN reader thread are a library of their own, so the VM probe and the benchmarks
# use exactly what the daemon runs.
add_library(drivelined_io STATIC socketcan_reader.cpp)
target_include_directories(drivelined_io PUBLIC "${CMAKE_SOURCE_DIR}")
target_link_libraries(drivelined_io PUBLIC driveline_can driveline_rt PRIVATE driveline_warnings)

file(GLOB daemon_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/main.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/daemon_*.cpp")
if(daemon_sources)
  add_executable(drivelined ${daemon_sources})
  set_target_properties(drivelined PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
  target_link_libraries(drivelined PRIVATE drivelined_io driveline CLI11::CLI11 spdlog::spdlog PkgConfig::SYSTEMD driveline_warnings)
endif()

# drivelined, the daemon: wires SocketCAN (or a log) -> ring -> pipeline -> publisher.
file(GLOB daemon_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
if(daemon_sources)
  add_executable(drivelined ${daemon_sources})
  set_target_properties(drivelined PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
  target_link_libraries(drivelined PRIVATE driveline CLI11::CLI11 spdlog::spdlog PkgConfig::SYSTEMD driveline_warnings)
endif()

# drivelined, the daemon: wires SocketCAN (or a log) -> ring -> pipeline -> publisher.
# Everything but main.cpp is the library drivelined_core (the reader thread, the frame ring,
# the daemon's config, state file, replay, publisher), so the tests, the VM probe and the
# benchmarks use exactly what the daemon runs; main.cpp only parses the command line.
file(GLOB core_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
list(REMOVE_ITEM core_sources "${CMAKE_CURRENT_SOURCE_DIR}/main.cpp")
add_library(drivelined_core STATIC ${core_sources})
target_include_directories(drivelined_core PUBLIC "${CMAKE_SOURCE_DIR}")
target_link_libraries(drivelined_core PUBLIC driveline_can driveline_rt driveline_pipeline driveline_rom
  PRIVATE driveline_report driveline_warnings spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json yaml-cpp
          PkgConfig::SYSTEMD ZLIB::ZLIB)

add_executable(drivelined main.cpp)
set_target_properties(drivelined PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
target_compile_definitions(drivelined PRIVATE DRIVELINED_VERSION="${PROJECT_VERSION}")
target_link_libraries(drivelined PRIVATE drivelined_core driveline CLI11::CLI11 spdlog::spdlog PkgConfig::SYSTEMD driveline_warnings)

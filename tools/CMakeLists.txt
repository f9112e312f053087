# The `driveline` command-line tool: one cmd_*.cpp per sub-command group.
file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/driveline/*.cpp")
add_executable(driveline_cli ${cli_sources})
set_target_properties(driveline_cli PROPERTIES OUTPUT_NAME driveline RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
target_link_libraries(driveline_cli PRIVATE driveline CLI11::CLI11 spdlog::spdlog driveline_warnings)

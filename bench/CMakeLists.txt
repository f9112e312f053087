# Benchmarks (Google Benchmark). Performance targets live here, never in unit tests.
# Run the release preset for figures: build/release/bin/driveline_bench
file(GLOB bench_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp")
if(NOT bench_sources)
  return()
endif()
add_executable(driveline_bench ${bench_sources})
set_target_properties(driveline_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
target_link_libraries(driveline_bench PRIVATE drivelined_core driveline benchmark::benchmark benchmark::benchmark_main driveline_warnings)
target_compile_definitions(driveline_bench PRIVATE DRIVELINE_SHARED_DIR="${DRIVELINE_SHARED_DIR}" DRIVELINE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The daemon's real-time figures (issue 9): a latency histogram of a paced replay through the
# daemon's ring and loop does not fit Google Benchmark's timed loop, so a plain executable
# printing tables. Run: build/release/bin/drivelined_bench 2>/tmp/drivelined_bench.log
add_executable(drivelined_bench drivelined_bench.cpp)
set_target_properties(drivelined_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
target_link_libraries(drivelined_bench PRIVATE drivelined_core CLI11::CLI11 spdlog::spdlog fmt::fmt driveline_warnings)
target_compile_definitions(drivelined_bench PRIVATE DRIVELINE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

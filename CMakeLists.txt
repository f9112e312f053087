cmake_minimum_required(VERSION 3.25)
project(drivelined VERSION 0.1.0 LANGUAGES CXX)

# One build for the library, the daemon, the CLI, the benchmarks and the tests.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DRIVELINE_WERROR "Treat compiler warnings as errors" ON)
option(DRIVELINE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(DRIVELINE_TESTS "Build the tests" ON)
option(DRIVELINE_BENCH "Build the benchmarks" ON)
option(DRIVELINE_PROOF_TESTS "Build the explainer's proof on concealed effects (minutes of twin replays)" ON)

include(cmake/warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)  # libfmt-dev (spdlog's): the pipeline's warning texts
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
# Compressed candump logs (.xz, .gz), read by lib/can only.
find_package(LibLZMA REQUIRED)
find_package(ZLIB REQUIRED)

# Where the shared corpus (DBC files, candump logs, the dissertation) lives: beside the checkout.
set(DRIVELINE_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder holding dbc-corpus/ and reference/")

add_subdirectory(lib)
if(DRIVELINE_FUZZ)
  # The fuzz build only needs the library and the fuzz targets.
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(tools)
add_subdirectory(daemon)
# cmake --install and cpack -G DEB (README "Install").
include(cmake/install.cmake)
include(cmake/package.cmake)

if(DRIVELINE_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(DRIVELINE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

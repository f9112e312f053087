# The driveline library: one CMake target per folder, in data-flow order, each linking only the
# stages below it (PRIVATE where a dependency does not show in its headers). A forbidden include
# then fails the link as well as tests/arch's include-rule test.
#
#   config/   configuration plumbing shared by the analyzer and the twin: the parameter table,
#             ConfigError, YAML and file helpers
#   can/      CAN frames, candump logs, DBC parser and codec, SocketCAN
#   rt/       real-time plumbing: the SPSC ring and the doorbell that wakes its consumer (generic,
#             knows nothing of CAN)
#   dsp/      resampling, IIR filters, ISO 2631-1 weightings, VDV
#   detect/   tip-in / tip-out / stab event detector
#   estimate/ shuffle, lash and FRF estimators, incremental statistics
#   rom/      reduced-order-model parameter store
#   pipeline/ the wiring: CAN frames -> channels -> detector -> estimators -> ROM, its config and JSON
#   twin/     lumped-parameter driveline digital twin and its modal analysis (beside, never below)
#   explain/  the mismatch explainer
# Each folder's sources are picked up by glob, so adding a file needs no edit here.

# driveline_stage(NAME [PUBLIC deps...] [PRIVATE deps...]): lib/NAME/*.cpp as driveline_NAME
# (header-only folders become INTERFACE targets).
function(driveline_stage name)
  cmake_parse_arguments(ARG "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp")
  set(target driveline_${name})
  if(sources)
    add_library(${target} STATIC ${sources})
    target_include_directories(${target} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_libraries(${target} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE} driveline_warnings)
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}")
    target_link_libraries(${target} INTERFACE ${ARG_PUBLIC} ${ARG_PRIVATE})
  endif()
endfunction()

driveline_stage(config PUBLIC yaml-cpp)
# config: the file reader and number formatter; liblzma, zlib: compressed logs. None in can's headers.
driveline_stage(can PRIVATE driveline_config LibLZMA::LibLZMA ZLIB::ZLIB)
driveline_stage(rt PUBLIC Boost::headers)
driveline_stage(dsp PUBLIC Eigen3::Eigen)
driveline_stage(detect PUBLIC driveline_dsp driveline_config)  # config: max_gears
driveline_stage(estimate PUBLIC driveline_dsp driveline_config PRIVATE PkgConfig::FFTW3)  # FFTW: the offline FRF only
# rom: can for the ROM frames (codec, E2E); zlib's crc32 and fmt for the state file's text, in no header.
driveline_stage(rom PUBLIC driveline_estimate driveline_can PRIVATE ZLIB::ZLIB fmt::fmt)
driveline_stage(pipeline PUBLIC driveline_can driveline_rt driveline_detect driveline_estimate driveline_rom driveline_config
                PRIVATE nlohmann_json::nlohmann_json fmt::fmt)
driveline_stage(twin PUBLIC driveline_can driveline_dsp driveline_config Eigen3::Eigen nlohmann_json::nlohmann_json)
driveline_stage(explain PUBLIC driveline_pipeline driveline_twin)

# Everything, for the tools, benchmarks and tests.
add_library(driveline INTERFACE)
target_link_libraries(driveline INTERFACE
  driveline_config driveline_can driveline_rt driveline_dsp driveline_detect driveline_estimate
  driveline_rom driveline_pipeline driveline_twin driveline_explain nlohmann_json::nlohmann_json)

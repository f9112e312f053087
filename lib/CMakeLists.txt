# The driveline library: one folder per pipeline stage, in data-flow order.
#   can/      CAN frames, candump logs, DBC parser and codec, SocketCAN
#   rt/       real-time plumbing: the SPSC ring between reader and processing threads
#   dsp/      resampling, IIR filters, ISO 2631-1 weightings
#   detect/   tip-in / tip-out / stab event detector
#   estimate/ shuffle, lash and VDV estimators
#   rom/      reduced-order-model parameter store and its CAN publication
#   twin/     lumped-parameter driveline digital twin and its modal analysis
#   explain/  the mismatch explainer
# Each stage's sources are picked up by folder, so adding a file needs no edit here.
set(DRIVELINE_STAGES can rt dsp detect estimate rom twin explain)
set(driveline_sources "")
foreach(stage IN LISTS DRIVELINE_STAGES)
  file(GLOB stage_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*.cpp")
  list(APPEND driveline_sources ${stage_sources})
endforeach()

add_library(driveline STATIC ${driveline_sources})
target_include_directories(driveline PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(driveline
  PUBLIC Eigen3::Eigen Boost::headers yaml-cpp nlohmann_json::nlohmann_json
  PRIVATE driveline_warnings PkgConfig::FFTW3)  # FFTW: estimate/frf.cpp only (the offline FRF)
set_target_properties(driveline PROPERTIES POSITION_INDEPENDENT_CODE ON)

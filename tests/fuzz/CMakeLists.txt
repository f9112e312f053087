# libFuzzer targets; built only by the `fuzz` preset (clang). Each fuzz_*.cpp is one target.
file(GLOB fuzz_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp")
foreach(src IN LISTS fuzz_sources)
  get_filename_component(name "${src}" NAME_WE)
  add_executable(${name} "${src}")
  # Every stage but the explainer, which no input path reaches (and which the fuzz build then skips).
  target_link_libraries(${name} PRIVATE driveline_config driveline_can driveline_rt driveline_dsp driveline_detect
                                        driveline_estimate driveline_rom driveline_pipeline driveline_twin
                                        nlohmann_json::nlohmann_json driveline_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE DRIVELINE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/fuzz")
endforeach()

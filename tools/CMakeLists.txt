# The `driveline` command-line tool: one cmd_*.cpp per sub-command group.
file(GLOB cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/driveline/*.cpp")
add_executable(driveline_cli ${cli_sources})
set_target_properties(driveline_cli PROPERTIES OUTPUT_NAME driveline RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
target_link_libraries(driveline_cli PRIVATE driveline CLI11::CLI11 spdlog::spdlog driveline_warnings)

# The run and explain reports (--report, issue 11): C++ writes the data, tools/report/ holds the pages. Their
# plotting library is the uPlot pinned in tools/report/package-lock.json, inlined at build time.
set(report_dir "${CMAKE_CURRENT_SOURCE_DIR}/report")
set(uplot_dist "${report_dir}/node_modules/uplot/dist")
if(NOT EXISTS "${uplot_dist}/uPlot.iife.min.js" OR NOT EXISTS "${uplot_dist}/uPlot.min.css")
  message(FATAL_ERROR "The run report's page needs uPlot from npm: run npm ci in tools/report "
                      "(tools/setup.sh does it; node and npm are Debian's nodejs and npm packages).")
endif()
set(report_assets_cpp "${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp")
set(report_asset_files
    "${report_dir}/template.html" "${report_dir}/report.js" "${report_dir}/report.css" "${report_dir}/explain.html"
    "${report_dir}/explain.js"
    "${uplot_dist}/uPlot.iife.min.js" "${uplot_dist}/uPlot.min.css")
add_custom_command(
  OUTPUT "${report_assets_cpp}"
  COMMAND "${CMAKE_COMMAND}" -DOUT=${report_assets_cpp} -DTEMPLATE=${report_dir}/template.html
          -DREPORT_JS=${report_dir}/report.js -DUPLOT_JS=${uplot_dist}/uPlot.iife.min.js
          -DUPLOT_CSS=${uplot_dist}/uPlot.min.css -DREPORT_CSS=${report_dir}/report.css
          -DEXPLAIN_TEMPLATE=${report_dir}/explain.html
          -DEXPLAIN_JS=${report_dir}/explain.js -P "${report_dir}/embed.cmake"
  DEPENDS ${report_asset_files} "${report_dir}/embed.cmake"
  COMMENT "Embedding the reports' pages (run and explain templates and scripts, uPlot)"
  VERBATIM)
file(GLOB report_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/driveline/report/*.cpp")
add_library(driveline_report STATIC ${report_sources} "${report_assets_cpp}")
target_include_directories(driveline_report PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/driveline/report")
target_link_libraries(driveline_report PUBLIC driveline nlohmann_json::nlohmann_json PRIVATE Eigen3::Eigen
                                                                                       driveline_warnings)
target_link_libraries(driveline_cli PRIVATE driveline_report)

# Where `driveline explain` finds the twin's own DBC for a recording in another DBC (--twin-dbc
# overrides): the source tree's, then the installed one (cmake/install.cmake's layout, whose
# default prefix is /usr).
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(_twin_prefix "/usr")
else()
  set(_twin_prefix "${CMAKE_INSTALL_PREFIX}")
endif()
target_compile_definitions(driveline_cli PRIVATE DRIVELINE_TWIN_DBC_SOURCE="${CMAKE_SOURCE_DIR}/dbc/vehicle.dbc"
                                                 DRIVELINE_TWIN_DBC_INSTALLED="${_twin_prefix}/share/drivelined/dbc/vehicle.dbc")

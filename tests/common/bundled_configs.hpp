// bundled_configs.hpp — the repository's own vehicle and analyzer files, loaded once per test
// executable (the twin and explain tests share them).
#pragma once

#include <string>

#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"

namespace bundled {

inline const std::string& source_dir() {
  static const std::string dir = DRIVELINE_SOURCE_DIR;
  return dir;
}

inline const dl::twin::VehicleParams& vehicle() {
  static const dl::twin::VehicleParams p = dl::twin::load_vehicle_yaml(source_dir() + "/config/vehicle.yaml");
  return p;
}

inline const dl::pipeline::AnalyzerConfig& analyzer() {
  static const dl::pipeline::AnalyzerConfig a =
      dl::pipeline::load_analyzer_config(source_dir() + "/config/analyzer.yaml");
  return a;
}

}  // namespace bundled

// fuzz_scenario.cpp — libFuzzer target for the scenario loader: arbitrary bytes as the text of a
// scenario over the committed vehicle (config/vehicle.yaml, loaded once).
// The contract: the text loads, or load_scenario_text throws config::ConfigError with at least
// one problem, none empty, each naming the origin. Anything else (a crash, another exception, a
// sanitizer report, a hang past -timeout) is a finding. The run is only loaded, never simulated.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "config/param_table.hpp"
#include "twin/params.hpp"
#include "twin/scenario.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

const std::string origin = "fuzz.yaml";

const dl::twin::VehicleParams& vehicle() {
  static const dl::twin::VehicleParams v =
      dl::twin::load_vehicle_yaml(std::string(DRIVELINE_SOURCE_DIR) + "/config/vehicle.yaml");
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const dl::twin::ScenarioRun run = dl::twin::load_scenario_text(text, origin, vehicle());
    check(run.scenario.duration_s > 0.0);
  } catch (const dl::config::ConfigError& e) {
    check(!e.problems().empty());
    for (const auto& p : e.problems()) check(p.rfind(origin, 0) == 0 && p.size() > origin.size());
  }
  return 0;
}

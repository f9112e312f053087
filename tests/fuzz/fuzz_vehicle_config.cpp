// fuzz_vehicle_config.cpp — libFuzzer target for the twin's vehicle file loader: arbitrary bytes
// as the text of a vehicle file (config/vehicle.yaml and variants as seeds).
// The contract: the text loads, or load_vehicle_yaml_text throws config::ConfigError with at
// least one problem, none empty, each naming the origin. Anything else (a crash, another
// exception, a sanitizer report, a hang past -timeout) is a finding. What loads also writes back
// (to_yaml) into a file that loads again.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "config/param_table.hpp"
#include "twin/params.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

const std::string origin = "fuzz.yaml";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  dl::twin::VehicleParams params;
  try {
    params = dl::twin::load_vehicle_yaml_text(text, origin);
  } catch (const dl::config::ConfigError& e) {
    check(!e.problems().empty());
    for (const auto& p : e.problems()) check(p.rfind(origin, 0) == 0 && p.size() > origin.size());
    return 0;
  }
  (void)dl::twin::load_vehicle_yaml_text(dl::twin::to_yaml(params, "fuzz"), origin);
  return 0;
}

// fuzz_analyzer_config.cpp — libFuzzer target for the analyzer configuration loader: arbitrary
// bytes as the text of an analyzer file, its relative paths (the DBC) resolved against the source
// tree's config/, so the committed config/analyzer.yaml and its variants load as they do there.
// The contract: the text loads, or load_analyzer_config_text throws config::ConfigError with at
// least one problem, none empty, each naming the origin. Anything else (a crash, another
// exception, a sanitizer report, a hang past -timeout) is a finding. What loads also writes back
// (analyzer_config_yaml, the --print-config text) into a file that loads to the same tunables.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "config/param_table.hpp"
#include "pipeline/pipeline_config.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

const std::string origin = "fuzz.yaml";
const std::string base_dir = std::string(DRIVELINE_SOURCE_DIR) + "/config";

void check_error(const dl::config::ConfigError& e) {
  check(!e.problems().empty());
  for (const auto& p : e.problems()) check(p.rfind(origin, 0) == 0 && p.size() > origin.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  dl::pipeline::AnalyzerConfig config;
  try {
    config = dl::pipeline::load_analyzer_config_text(text, origin, base_dir);
  } catch (const dl::config::ConfigError& e) {
    check_error(e);
    return 0;
  }
  const std::string written = dl::pipeline::analyzer_config_yaml(config, "# fuzz");
  const dl::pipeline::AnalyzerConfig back = dl::pipeline::load_analyzer_config_text(written, origin, base_dir);
  for (const auto& t : dl::pipeline::tunables()) check(t.get(back.pipeline) == t.get(config.pipeline));
  return 0;
}

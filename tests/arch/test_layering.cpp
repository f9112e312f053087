// test_layering.cpp — the include rules between the lib/ folders (issue 7), read from the
// #include lines themselves so that a later change cannot break them silently. The CMake
// targets (one per folder, lib/CMakeLists.txt) link only what these rules allow, so most
// violations also fail the link; this test names the file and line.
//
// Data flow, bottom to top: config, can, rt | dsp -> detect -> estimate -> rom -> pipeline;
// twin beside (a truth source nothing in the analysis path includes); explain on top.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace {

struct IncludeLine {
  std::string file;  // "rt/spsc_ring.hpp", relative to lib/
  int line = 0;
  std::string target;  // "can/can_frame.hpp"
};

// Folder -> the project folders its files may include (itself always).
const std::map<std::string, std::set<std::string>>& allowed() {
  static const std::map<std::string, std::set<std::string>> rules{
      {"config", {}},
      {"can", {"config"}},  // none of the science
      {"rt", {}},           // generic: nothing of can
      {"dsp", {"config"}},
      {"detect", {"dsp", "config"}},
      {"estimate", {"dsp", "detect", "config"}},
      {"rom", {"can", "estimate", "config"}},                                     // can: the ROM frames' codec and E2E
      {"pipeline", {"can", "rt", "dsp", "detect", "estimate", "rom", "config"}},  // rt: the deferred fits' rings
      {"twin", {"can", "dsp", "detect", "config"}},
      {"explain", {"can", "dsp", "detect", "estimate", "rom", "pipeline", "twin", "config"}},
  };
  return rules;
}

// The quoted target of an `#include "..."` line, or empty. By hand rather than std::regex: GCC 12
// warns inside <regex> under -O1 with the sanitizers (maybe-uninitialized), and the rule is tiny.
std::string quoted_include(const std::string& text) {
  std::size_t i = text.find_first_not_of(" \t");
  if (i == std::string::npos || text[i] != '#') return {};
  i = text.find_first_not_of(" \t", i + 1);
  if (i == std::string::npos || text.compare(i, 7, "include") != 0) return {};
  const std::size_t open = text.find_first_not_of(" \t", i + 7);
  if (open == std::string::npos || text[open] != '"') return {};
  const std::size_t close = text.find('"', open + 1);
  return close == std::string::npos ? std::string{} : text.substr(open + 1, close - open - 1);
}

std::vector<IncludeLine> read_includes(const std::filesystem::path& lib) {
  std::vector<IncludeLine> out;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(lib)) {
    const auto ext = entry.path().extension();
    if (!entry.is_regular_file() || (ext != ".hpp" && ext != ".cpp" && ext != ".h")) continue;
    std::ifstream in(entry.path());
    std::string text;
    int n = 0;
    while (std::getline(in, text)) {
      ++n;
      const std::string target = quoted_include(text);
      if (!target.empty()) out.push_back({std::filesystem::relative(entry.path(), lib).generic_string(), n, target});
    }
  }
  return out;
}

std::string folder_of(const std::string& path) { return path.substr(0, path.find('/')); }

// Every broken rule as "lib/FILE:LINE: includes TARGET (FOLDER may include ...)".
std::vector<std::string> violations(const std::vector<IncludeLine>& includes, const std::filesystem::path& lib) {
  std::vector<std::string> out;
  for (const IncludeLine& inc : includes) {
    const std::string from = folder_of(inc.file);
    const std::string to = folder_of(inc.target);
    const std::string at = "lib/" + inc.file + ":" + std::to_string(inc.line) + ": includes " + inc.target;
    const auto rule = allowed().find(from);
    if (rule == allowed().end()) {
      out.push_back(at + " (folder '" + from + "' has no layering rule: add it to tests/arch)");
      continue;
    }
    if (inc.target.find('/') == std::string::npos) {
      out.push_back(at + " (project headers are included by their folder path)");
      continue;
    }
    if (to != from && rule->second.count(to) == 0) {
      std::string list;
      for (const auto& f : rule->second) list += (list.empty() ? "" : ", ") + f;
      out.push_back(at + " (" + from + " may include only " + (list.empty() ? "itself" : list) + ")");
    } else if (!lib.empty() && !std::filesystem::exists(lib / inc.target)) {
      out.push_back(at + " (no such file under lib/)");
    }
  }
  return out;
}

}  // namespace

TEST_CASE("layering: every #include under lib/ follows the data-flow rules", "[arch]") {
  const std::filesystem::path lib = std::filesystem::path(DRIVELINE_SOURCE_DIR) / "lib";
  const std::vector<IncludeLine> includes = read_includes(lib);
  REQUIRE(includes.size() > 100);  // the scan saw the tree
  const std::vector<std::string> broken = violations(includes, lib);
  std::string text;
  for (const auto& b : broken) text += b + "\n";
  INFO(text);
  CHECK(broken.empty());
}

TEST_CASE("layering: include lines are read as the preprocessor reads them", "[arch]") {
  CHECK(quoted_include("#include \"can/codec.hpp\"") == "can/codec.hpp");
  CHECK(quoted_include("  #  include   \"rt/spsc_ring.hpp\"  // why") == "rt/spsc_ring.hpp");
  CHECK(quoted_include("#include <vector>").empty());
  CHECK(quoted_include("// #include \"twin/params.hpp\"").empty());
  CHECK(quoted_include("#pragma once").empty());
}

TEST_CASE("layering: the rule checker catches what the issue forbids", "[arch]") {
  const std::vector<IncludeLine> bad{
      {"rt/spsc_ring.hpp", 3, "can/can_frame.hpp"},  // rt includes nothing of can
      {"can/codec.cpp", 4, "dsp/sos.hpp"},           // can includes none of the science
      {"dsp/vdv.cpp", 5, "rt/spsc_ring.hpp"},        // dsp/detect/estimate: no rt, rom,
      {"detect/event.cpp", 6, "rom/rom_store.hpp"},  //   pipeline, twin
      {"estimate/lash.cpp", 7, "pipeline/pipeline.hpp"},
      {"estimate/shuffle.cpp", 8, "twin/modal.hpp"},
      {"rom/rom_store.hpp", 9, "pipeline/pipeline.hpp"},  // rom: no pipeline, twin
      {"rom/rom_store.cpp", 10, "twin/params.hpp"},
      {"twin/model.cpp", 11, "estimate/stats.hpp"},  // twin: no estimate, rom, pipeline
      {"twin/recorder.cpp", 12, "rom/rom_store.hpp"},
      {"twin/sweep.cpp", 13, "pipeline/pipeline.hpp"},
      {"pipeline/pipeline_config.cpp", 14, "twin/params.hpp"},  // the analyzer owns its vehicle
      {"newstage/x.cpp", 15, "can/codec.hpp"},                  // a folder without a rule
      {"pipeline/pipeline.cpp", 16, "explain/replay.hpp"},      // explain sits on top: nothing below
      {"twin/recorder.cpp", 17, "explain/replay.hpp"},          //   it, the twin included, uses it
      {"can/candump.cpp", 18, "explain/replay.hpp"},
  };
  const std::vector<std::string> broken = violations(bad, {});
  CHECK(broken.size() == bad.size());
  const std::vector<IncludeLine> good{{"twin/recorder.cpp", 1, "can/codec.hpp"},
                                      {"rom/rom_store.hpp", 2, "estimate/stats.hpp"},
                                      {"pipeline/pipeline.hpp", 3, "rom/rom_store.hpp"},
                                      {"explain/replay.cpp", 4, "twin/recorder.hpp"},
                                      {"explain/replay.hpp", 5, "pipeline/pipeline_config.hpp"}};
  CHECK(violations(good, {}).empty());
}

// The daemon is the analysis path in a process: the twin and the explainer stay out of it.
TEST_CASE("layering: the daemon includes neither the twin nor the explainer", "[arch]") {
  const std::filesystem::path daemon = std::filesystem::path(DRIVELINE_SOURCE_DIR) / "daemon";
  const std::vector<IncludeLine> includes = read_includes(daemon);
  REQUIRE(includes.size() > 10);  // the scan saw the daemon's sources
  std::string text;
  for (const IncludeLine& inc : includes) {
    const std::string to = folder_of(inc.target);
    if (to == "twin" || to == "explain")
      text += "daemon/" + inc.file + ":" + std::to_string(inc.line) + ": includes " + inc.target + "\n";
  }
  INFO(text);
  CHECK(text.empty());
}

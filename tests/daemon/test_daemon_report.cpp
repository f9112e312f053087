// test_daemon_report.cpp — drivelined --report (issue 11): the run report the daemon writes at exit
// is the one `driveline analyze --report` writes, from the same code: its data blob's analysis is
// the daemon's --json document, whose events and ROM are analyze's, with one plot entry per event
// and the same curves, FRF and timeline as analyze's report of the recording; a report that cannot
// be written fails the run by name and leaves --json and the state file written. The page in a
// browser is tests/report/browser_test.mjs --daemon. Needs drivelined and driveline_cli.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "report_page.hpp"
#include "run_tool.hpp"

namespace {

using json = nlohmann::ordered_json;
using run_tool::read_file;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string daemon_config = source_dir + "/config/drivelined.yaml";

json report_blob(const std::string& html_path) { return report_page::data(read_file(html_path)); }

// Buckets of the timeline holding at least one sample of some channel.
std::size_t timeline_samples(const json& timeline) {
  std::size_t n = 0;
  for (const json& channel : timeline["max"]) {
    for (const json& v : channel)
      if (v.is_number()) ++n;
  }
  return n;
}

}  // namespace

TEST_CASE("a lossless replay's report holds the daemon's --json and analyze's events, ROM and curves") {
  const std::string name = "rough_g4_73";  // 143 s, a few dozen events
  const std::string log = source_dir + "/data/recordings/" + name + ".log.xz";
  const std::string d_json = temp_path(name + ".daemon.json");
  const std::string d_html = temp_path(name + ".daemon.html");
  const std::string a_json = temp_path(name + ".analyze.json");
  const std::string a_html = temp_path(name + ".analyze.html");
  const run_tool::Run d = run_tool::drivelined("--config " + daemon_config + " --no-state --replay " + log +
                                               " --rate max --json " + d_json + " --report " + d_html);
  INFO(d.err.substr(0, 3000));
  REQUIRE(d.exit_code == 0);
  CHECK(d.err.find("report: " + d_html + " written") != std::string::npos);
  const run_tool::Run a = run_tool::driveline("analyze --config " + source_dir + "/config/analyzer.yaml --log " + log +
                                              " --json " + a_json + " --report " + a_html + " -q");
  REQUIRE(a.exit_code == 0);

  const json blob = report_blob(d_html);
  const json daemon = json::parse(read_file(d_json));
  const json analyze = json::parse(read_file(a_json));
  CHECK(blob["format"] == "driveline-run-report");
  // The analysis member is the --json document itself, key order included.
  CHECK(blob["analysis"].dump(2) == daemon.dump(2));
  REQUIRE(daemon["events"].size() >= 10);
  CHECK(daemon["events"].dump(2) == analyze["events"].dump(2));
  CHECK(daemon["rom"].dump(2) == analyze["rom"].dump(2));
  CHECK(daemon["diagnostics"]["warnings"].dump() == analyze["diagnostics"]["warnings"].dump());
  // One plot entry per event, in event order, and every curve re-fitted to the reported result.
  REQUIRE(blob["event_plots"].size() == daemon["events"].size());
  for (std::size_t i = 0; i < daemon["events"].size(); ++i) {
    INFO("event " << i);
    CHECK(blob["event_plots"][i]["t_s"] == daemon["events"][i]["t_s"]);
    CHECK(blob["event_plots"][i]["type"] == daemon["events"][i]["type"]);
  }
  CHECK(blob["source"]["lash_mismatches"] == 0);
  CHECK(blob["source"]["events_without_plots"] == 0);
  CHECK(blob["source"]["log"] == log);
  CHECK(blob["source"]["lines"] == analyze["diagnostics"]["log"]["lines"]);
  // The timeline covers the recording: samples in many buckets, the span the analyzer saw.
  CHECK(timeline_samples(blob["timeline"]) > 1000);
  // What the daemon drew is what the analyzer drew: the same code over the same rows and windows,
  // the fits deferred to the worker in one and inline in the other.
  const json offline = report_blob(a_html);
  CHECK(blob["source"]["span_s"] == offline["source"]["span_s"]);
  CHECK(blob["event_plots"].dump() == offline["event_plots"].dump());
  CHECK(blob["timeline"].dump() == offline["timeline"].dump());
  CHECK(blob["vdv"].dump() == offline["vdv"].dump());
  CHECK(!blob["frf"].empty());
  CHECK(blob["frf"].dump() == offline["frf"].dump());
  CHECK(blob["frf_skipped"].dump() == offline["frf_skipped"].dump());
  for (const auto& p : {d_json, d_html, a_json, a_html}) std::filesystem::remove(p);
}

TEST_CASE("a report that cannot be written fails the run by its path, with --json and the state still written") {
  const std::string log = source_dir + "/data/recordings/rough_g4_73.log.xz";
  // A path under a regular file: no user, root included, can create it.
  const std::string blocker = temp_path("not_a_folder");
  run_tool::write_file(blocker, "x");
  const std::string report = blocker + "/run.html";
  const std::string out = temp_path("unwritable.json");
  const std::string state = temp_path("unwritable.state");
  const run_tool::Run d = run_tool::drivelined("--config " + daemon_config + " --state " + state + " --replay " + log +
                                               " --rate max --json " + out + " --report " + report);
  INFO(d.err.substr(0, 3000));
  CHECK(d.exit_code != 0);
  CHECK(d.err.find(report + ": cannot write") != std::string::npos);
  CHECK(!std::filesystem::exists(report));
  REQUIRE(std::filesystem::exists(out));
  CHECK(json::parse(read_file(out))["events"].size() >= 10);
  CHECK(std::filesystem::exists(state));
  CHECK(d.err.find("stopped after") != std::string::npos);
  for (const auto& p : {blocker, out, state}) std::filesystem::remove(p);
}

// explain_report.hpp — the explain report of `driveline explain --report explain.html` (issue 11):
// one self-contained HTML file, the page (tools/report/explain.html, explain.js, uPlot) embedded
// at build time and the run's data inlined as one JSON blob.
//
// Design note. As for the run report, C++ writes the data and the page draws it. The blob's
// "explain" member is exactly what `explain --json` writes, so the page's findings and ROM tables
// show the same numbers. What the JSON has no room for is the whole recording before and after:
// per channel the recorded trace and the residuals of the believed and the final model, min/max
// per time bucket (decimator.hpp), and the events with their training/held-out half. This file
// knows no explainer type (plain spans in), so whatever links the report library does not pull
// the twin in.
//
// Blob layout (version 1):
//   {"format": "driveline-explain-report", "version": 1,
//    "source": {"vehicle", "analyzer", "dbc", "log", "wall_s"},
//    "explain": {...},                                    // = explain --json
//    "overview": {"width_s", "names": ["<channel>/recorded", "<channel>/before", "<channel>/after", ...],
//                 "min": [[...] per name], "max": [...]},  // residual = recorded - simulated; null = none
//    "events": [{"t_s", "type", "gear", "heldout"}]}       // s from the grid's first row
#pragma once

#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dl::report {

struct ExplainSource {
  std::string vehicle_path;
  std::string analyzer_path;
  std::string dbc_path;
  std::string log_path;
  double wall_s = 0.0;
};

// One channel on the recording's grid: the three traces have one length (NaN: no sample).
struct OverviewChannel {
  std::string name;
  std::span<const double> recorded;
  std::span<const double> before;  // the believed vehicle, nuisances fitted
  std::span<const double> after;   // with every added effect
};

struct OverviewEvent {
  double t_s = 0.0;  // from the grid's first row
  std::string type;  // TI, TO, SB
  int gear = 0;
  bool heldout = false;
};

// Channels whose recorded trace has no finite sample are left out.
[[nodiscard]] nlohmann::ordered_json explain_overview_json(double rate_hz, std::span<const OverviewChannel> channels);

[[nodiscard]] nlohmann::ordered_json explain_report_data(const nlohmann::ordered_json& explain,
                                                         const ExplainSource& source,
                                                         const nlohmann::ordered_json& overview,
                                                         std::span<const OverviewEvent> events);

// The page with `data` inlined. Throws std::runtime_error when an embedded asset could end its
// <script> early.
[[nodiscard]] std::string render_explain_report(const nlohmann::ordered_json& data);

}  // namespace dl::report

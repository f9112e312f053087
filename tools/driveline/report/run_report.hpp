// run_report.hpp — the run report of `driveline analyze --report run.html` (issue 11): one
// self-contained HTML file, the page (tools/report/template.html, report.js, uPlot) embedded at
// build time and the run's data inlined as one JSON blob.
//
// Design note. C++ writes the data, the page draws it. The blob's "analysis" member is exactly
// what `analyze --json` writes (pipeline_json.hpp), so the report's tables show the same numbers;
// the rest is what the JSON output has no room for: the timeline (grid channels as min/max per
// bucket, decimator.hpp), the VDV/TWVDV windows, and per event the curves of event_plots.hpp.
// A RunRecorder observes the pipeline (rows, event windows) while it runs; it allocates, so it
// belongs to the offline tool (or the daemon run with --report), never to the frame path.
//
// Blob layout (version 1):
//   {"format": "driveline-run-report", "version": 1,
//    "source": {"config", "dbc", "log", "lines", "malformed_lines", "wall_s", "grid_rate_hz",
//               "span_s": [first row, last row] (s from the first frame)},
//    "analysis": {"events", "rom", "diagnostics"},            // = analyze --json
//    "timeline": {"width_s", "names": [...], "min": [[...] per name], "max": [...]},  // null = no sample
//    "vdv": {"width_s", "names": ["vdv", "twvdv"], "min", "max"},  // window ends, m/s^1.75
//    "event_plots": [{"type", "t_s", "gear", "shuffle_status", "shuffle": {"t0_s", "dt_s",
//                     "band_hz", "bandpassed", "fit", "amplitude", "freq_hz", "zeta", "r2", "signal"} | null,
//                     "lash_status", "lash": {"torque_nm", "displacement_deg", "coast": {slope,
//                     intercept, torque_lo_nm, torque_hi_nm}, "drive": {...}, "lash_deg",
//                     "lash_sigma_deg"} | null}]}
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decimator.hpp"
#include "estimate/lash.hpp"
#include "pipeline/pipeline.hpp"

namespace dl::report {

struct RunSource {
  std::string config_path;
  std::string dbc_path;
  std::string log_path;
  std::uint64_t lines = 0;
  std::uint64_t malformed_lines = 0;
  double wall_s = 0.0;
};

// Timeline buckets at most (the page's charts are at most a few thousand pixels wide) and the
// per-event trace length: with these an hour's report stays a few MB.
inline constexpr std::size_t timeline_buckets = 4096;
inline constexpr std::size_t event_trace_points = 300;

class RunRecorder {
 public:
  // Configures its own lash estimator like the pipeline's; the pipeline must outlive it.
  explicit RunRecorder(const pipeline::Pipeline& pipeline);
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // The pipeline's row observer (pass `this` as the context).
  static void observe_row(void* self, const detect::DetectorRow& row, int gear) noexcept;
  // To be called from the event-window observer (the pipeline has one slot; the caller may share it).
  void observe_event(const pipeline::EventResult& r, const detect::EventWindow& w) noexcept;
  void add_window(const pipeline::VdvWindowResult& w) noexcept;

  // Events whose lash curves were left out because the re-run disagreed with the pipeline's
  // result (should be 0; the page says so when not) and events the recorder could not store.
  [[nodiscard]] std::uint64_t lash_mismatches() const noexcept { return lash_mismatches_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

  // The whole blob; `analysis` is the --json document.
  [[nodiscard]] nlohmann::ordered_json data(const nlohmann::ordered_json& analysis, const RunSource& source) const;

 private:
  void record_event(const pipeline::EventResult& r, const detect::EventWindow& w);
  const pipeline::Pipeline* pipeline_;
  estimate::LashEstimator lash_;
  std::vector<double> lash_torque_;
  MinMaxDecimator timeline_;
  MinMaxDecimator vdv_;
  bool have_row_ = false;
  double first_row_s_ = 0.0;
  double last_row_s_ = 0.0;
  nlohmann::ordered_json events_ = nlohmann::ordered_json::array();
  std::uint64_t lash_mismatches_ = 0;
  std::uint64_t dropped_ = 0;
};

// The page with `data` inlined. Throws std::runtime_error when an embedded asset could end its
// <script> early (it never should; the build's assets are checked by tests/report).
[[nodiscard]] std::string render_run_report(const nlohmann::ordered_json& data);

}  // namespace dl::report

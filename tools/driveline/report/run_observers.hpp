// run_observers.hpp — what the run report observes of a pipeline, shared by `driveline analyze
// --report` and `drivelined --report` so that both write the same report from the same code.
//
// Design note. The pipeline has one event-window observer slot (pipeline.hpp); the report needs
// two consumers of it, the RunRecorder (per-event curves) and the FRF of Fig. 38 (seat
// acceleration over prop-shaft torque, Welch-averaged per gear over the clean TI windows), so
// RunObservers fans the slot out. Both consumers read the window inside the observer call, the
// only time it is valid, and keep what they need (the recorder its thinned curves, the FRF its
// running spectra). With deferred fits (the daemon) the pipeline calls the observer when it
// applies a finished fit, in event order, on the thread that owns the pipeline: the curves are
// drawn from the same results the JSON and the ROM hold. Offline code: the event observer
// allocates (JSON, spectra); the row observer and the VDV windows fill fixed buffers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include <nlohmann/json.hpp>

#include "estimate/frf.hpp"
#include "pipeline/pipeline.hpp"
#include "run_report.hpp"

namespace dl::report {

// Welch segment of the report's FRF when nobody asks otherwise (analyze --frf-segment): 2 s at the
// 500 Hz grid, so 0.5 Hz bins resolve a 2-10 Hz shuffle peak; half overlap, Hann.
inline constexpr std::size_t default_frf_segment = 1024;

struct FrfCollector {
  estimate::FrfTable table;
  std::uint64_t ti_windows = 0;
  std::uint64_t unclean = 0;    // prop torque or seat acceleration absent or invalid in the window
  std::uint64_t truncated = 0;  // cut short by the end of the log
  std::uint64_t refused = 0;    // the accumulator's refusals (too short, gear outside 1..config::max_gears)
};

// The table for the grid rate `sample_rate_hz`, segments of `segment` samples, half overlap. False
// (with *error the reason) when the accumulator refuses the segment.
bool configure_frf(FrfCollector& c, double sample_rate_hz, std::size_t segment, std::string_view* error);

// One analysed event: its TI window, when clean and complete, into the event's gear.
void collect_frf(FrfCollector& c, const pipeline::EventResult& r, const detect::EventWindow& w) noexcept;

// Per gear with TI windows, |H1| and coherence up to 20 Hz: the report's "frf" member.
[[nodiscard]] nlohmann::ordered_json frf_json(const FrfCollector& c);
// The counts of windows the FRF left out: the report's "frf_skipped" member.
[[nodiscard]] nlohmann::ordered_json frf_skipped_json(const FrfCollector& c);

// The consumers of one run; a null member is not fed.
struct RunObservers {
  FrfCollector* frf = nullptr;
  RunRecorder* report = nullptr;
};

// Installs on `p` the recorder's row observer (when `o.report` is set) and the event-window
// observer feeding both (when either is set). `o` and what it points to must outlive the run.
void attach(pipeline::Pipeline& p, RunObservers& o) noexcept;

// The report's blob: the recorder's data (run_report.hpp) with the FRF members added.
[[nodiscard]] nlohmann::ordered_json run_report_data(const RunRecorder& recorder, const FrfCollector& frf,
                                                     const nlohmann::ordered_json& analysis, const RunSource& source);

}  // namespace dl::report

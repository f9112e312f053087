// pipeline_json.hpp — the pipeline's results as the JSON other tools read (issue 4 item 9).
//
//   {"events": [{"type", "t_s", "gear", "ramp_rate_nm_s", "peak_torque_nm", "slip_factor", "tcc",
//                "lockup", "pp_tiss_rpm", "pp_seat_g", "lash_crossings", "impact_side", "freq_hz",
//                "zeta", "vdv", "twvdv"}],
//    "rom": {"3": {"ti": {"freq_hz", "zeta", "std_hz", "n", "freq_ci95_hz", "zeta_ci95", "status"},
//                  "to": {...}, "ti_open": {...}, "to_open": {...}, "lash_deg", "lash_std_deg",
//                  "lash_n", "k_drive_nm_deg", "k_coast_nm_deg", "lash_ci95_deg",
//                  "lash_birge_ratio", "lash_status"}},
//    "diagnostics": {...}}
//
// Meanings. t_s: seconds from the first frame of the input. ramp_rate_nm_s and peak_torque_nm:
// the measured prop-shaft torque when that channel is bound (the dissertation finds it the better
// predictor, Fig. 27-31), else the CAN engine torque. slip_factor: Eq. 10 in rpm s over the
// metric window. tcc: "locked" | "controlled_slip" | "open" | "unknown" over the metric window;
// lockup: "locked" | "open" | "unknown" during the free decay, which files the shuffle estimate
// under ti/to (locked, or unknown: no converter state known) or ti_open/to_open (open or
// slipping: the engine decoupled, another mode). pp_tiss_rpm: band-passed
// peak-to-peak TIS speed. impact_side of the first lash crossing: "differential" (coast-to-drive)
// | "transmission" (drive-to-coast) | "none" | "unknown". freq_hz / zeta: the event's shuffle
// estimate; vdv / twvdv: peak of the 1.5 s windows overlapping the event (m/s^1.75; TWVDV in the
// configured form). rom: per gear, medians of the accepted events with the sample std and count;
// lash in TIS-plane degrees, stiffness in TIS-plane Nm per degree. freq_ci95_hz / zeta_ci95:
// [lo, hi], the 95 % interval of the accepted events' mean (mean +- t s / sqrt(n); null below two
// events). status: "none" (no event) | "one_event" (a value, no interval) | "ok" |
// "not_converged" (the half-width exceeds stats.max_freq_ci95_rel of the value, or the interval
// does not hold the median: freq_hz and zeta are null, the interval stays). lash_deg: the inverse-variance weighted
// mean of the per-event values (each with its own uncertainty) that pass a median/MAD screen over all stored values;
// lash_ci95_deg: [lo, hi] its 95 % interval, the wider of the per-event sigmas' and the scatter's
// (lash_birge_ratio: scatter over promise, ~1 when the per-event sigmas are honest);
// lash_status: "none" | "ok" | "not_converged" (half-width above stats.max_lash_ci95_rel of the
// value: lash_deg null, the interval shown). diagnostics.alignment: the lag estimate
// (AlignmentConfig): residual_lag_s, the median per-event lag of the speeds behind the prop
// torque's derivative after the declared latencies (positive: speeds late), with ci95_s [lo, hi],
// both null below alignment.min_events usable tip-ins (events_used); declared_latency_s the
// bindings' latencies it was measured against; status counts by estimate::LagStatus. A value that
// could not be computed is null, never NaN.
#pragma once

#include <cstdint>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline.hpp"

namespace dl::pipeline {

[[nodiscard]] nlohmann::ordered_json event_json(const EventResult& r, std::int64_t origin_ns);
[[nodiscard]] nlohmann::ordered_json rom_json(const rom::RomSnapshot& rom);
[[nodiscard]] nlohmann::ordered_json diagnostics_json(const PipelineDiagnostics& d);

}  // namespace dl::pipeline

#include "pipeline/pipeline_json.hpp"

#include "config/gears.hpp"

#include <cmath>
#include <string>

namespace dl::pipeline {
namespace {

using nlohmann::ordered_json;

ordered_json number(const detect::Metric& m) {
  return m.valid && std::isfinite(m.value) ? ordered_json(m.value) : ordered_json(nullptr);
}
ordered_json number(bool valid, double v) {
  return valid && std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr);
}

ordered_json interval(const estimate::Interval& i) {
  if (!i.valid || !std::isfinite(i.lo) || !std::isfinite(i.hi)) return nullptr;
  return ordered_json::array({i.lo, i.hi});
}

// "none": no event; "one_event": a value without an interval; "not_converged": the interval is
// wider than the limit, so the value is withheld (null) and only the interval shown.
const char* shuffle_status(const rom::ShuffleParams& p) {
  if (!p.valid) return "none";
  if (!p.freq_ci95_hz.valid) return "one_event";
  return p.converged ? "ok" : "not_converged";
}

ordered_json shuffle_json(const rom::ShuffleParams& p) {
  const bool shown = p.valid && (p.converged || !p.freq_ci95_hz.valid);
  return {{"freq_hz", number(shown, p.freq_hz)},
          {"zeta", number(shown, p.zeta)},
          {"std_hz", number(p.n >= 2, p.std_hz)},  // one event has no spread: null, not 0
          {"n", p.n},
          {"freq_ci95_hz", interval(p.freq_ci95_hz)},
          {"zeta_ci95", interval(p.zeta_ci95)},
          {"status", shuffle_status(p)}};
}

ordered_json resampler_json(const dsp::ResamplerCounters& c) {
  return {{"accepted", c.accepted},
          {"gaps", c.gaps},
          {"duplicates", c.duplicates},
          {"backwards", c.backwards},
          {"nonfinite", c.nonfinite},
          {"stale_outputs", c.stale_outputs},
          {"history_misses", c.history_misses}};
}

ordered_json detector_json(const detect::DetectorCounters& c) {
  return {{"rows", c.rows},
          {"rows_without_trigger", c.rows_without_trigger},
          {"triggers_ti", c.triggers_ti},
          {"triggers_to", c.triggers_to},
          {"triggers_sb", c.triggers_sb},
          {"events", c.events},
          {"rejected_no_gear", c.rejected_no_gear},
          {"rejected_shift", c.rejected_shift},
          {"rejected_ratio", c.rejected_ratio},
          {"rejected_busy", c.rejected_busy},
          {"rejected_truncated", c.rejected_truncated},
          {"truncated_events", c.truncated_events},
          {"gear_changes", c.gear_changes},
          {"gear_unknown_rows", c.gear_unknown_rows},
          {"gear_reported_rows", c.gear_reported_rows},
          {"gear_inferred_rows", c.gear_inferred_rows},
          {"gear_out_of_range_rows", c.gear_out_of_range_rows},
          {"windows_with_invalid", c.windows_with_invalid},
          {"filter_failures", c.filter_failures}};
}

// Every status with a count, named by the estimator's own to_string (so new statuses show up).
template <class Status, std::size_t N>
ordered_json status_json(const std::array<std::uint64_t, N>& counts) {
  ordered_json j = ordered_json::object();
  for (std::size_t s = 0; s < N; ++s) {
    if (counts[s] != 0) j[std::string(to_string(static_cast<Status>(s)))] = counts[s];
  }
  return j;
}

// Residual lag of the speeds behind the torque after the declared latencies (positive: the speeds
// late), from min_events usable tip-ins on; the latencies it was measured against beside it.
ordered_json alignment_json(const AlignmentDiagnostics& a) {
  const estimate::LagSummary& r = a.residual;
  ordered_json declared = ordered_json::object();
  declared["tiss_rpm"] = a.tiss_latency_s;
  declared[std::string(a.downstream == dsp::Channel::diff_speed_rpm ? "diff_speed_rpm" : "wheel_rpm")] =
      a.downstream_latency_s;
  declared["prop_torque_nm"] = a.torque_latency_s;
  return {{"estimate_lag", a.enabled},
          {"residual_lag_s", number(r.ci95_s.valid, r.median_s)},
          {"ci95_s", interval(r.ci95_s)},
          {"events_used", r.used},
          {"events_stored", r.stored},
          {"std_s", number(r.used >= 2, r.std_s)},
          {"status", status_json<estimate::LagStatus>(a.status)},
          {"skipped", a.skipped},
          {"declared_latency_s", declared}};
}

}  // namespace

ordered_json event_json(const EventResult& r, std::int64_t origin_ns) {
  const detect::Event& e = r.event;
  const detect::Metric& ramp = e.measured_ramp_nm_s.valid ? e.measured_ramp_nm_s : e.requested_ramp_nm_s;
  const detect::Metric& peak = e.peak_torque_nm.valid ? e.peak_torque_nm : e.peak_engine_torque_nm;
  const detect::Metric& pp_tis = e.pp_rpm[static_cast<std::size_t>(detect::SpeedChannel::tis)];
  ordered_json j;
  j["type"] = std::string(detect::to_string(e.type));
  j["t_s"] = static_cast<double>(e.t_ns - origin_ns) * 1e-9;
  j["gear"] = e.gear;
  j["ramp_rate_nm_s"] = number(ramp);
  j["peak_torque_nm"] = number(peak);
  j["slip_factor"] = number(e.slip_factor_rpm_s);
  j["tcc"] = std::string(detect::to_string(e.tcc));
  j["lockup"] = std::string(detect::to_string(e.decay_lockup));  // during the decay: the ROM bucket
  j["pp_tiss_rpm"] = number(pp_tis);
  j["pp_seat_g"] = number(e.pp_seat_g);
  j["lash_crossings"] = e.lash_crossings >= 0 ? ordered_json(e.lash_crossings) : ordered_json(nullptr);
  j["impact_side"] = std::string(detect::to_string(e.impact_side));
  j["freq_hz"] = number(r.shuffle.ok(), r.shuffle.freq_hz);
  j["zeta"] = number(r.shuffle.ok(), r.shuffle.zeta);
  j["shuffle_signal"] = r.shuffle_run ? ordered_json(std::string(to_string(r.shuffle_signal))) : ordered_json(nullptr);
  j["vdv"] = number(r.vdv_valid, r.vdv);
  j["twvdv"] = number(r.vdv_valid, r.twvdv);
  return j;
}

ordered_json rom_json(const rom::RomSnapshot& rom) {
  ordered_json j = ordered_json::object();
  for (int g = 1; g <= config::max_gears; ++g) {
    const rom::GearParams& p = rom.of(g);
    if (!p.any()) continue;
    const rom::LashParams& l = p.lash;
    j[std::to_string(g)] = {{"ti", shuffle_json(p.ti)},
                            {"to", shuffle_json(p.to)},
                            {"ti_open", shuffle_json(p.ti_open)},
                            {"to_open", shuffle_json(p.to_open)},
                            {"lash_deg", number(l.valid && l.converged, l.lash_deg)},
                            {"lash_std_deg", number(l.n >= 2, l.lash_std_deg)},
                            {"lash_n", l.n},
                            {"k_drive_nm_deg", number(l.valid, l.k_drive_nm_per_deg)},
                            {"k_coast_nm_deg", number(l.valid, l.k_coast_nm_per_deg)},
                            {"lash_ci95_deg", interval(l.lash_ci95_deg)},
                            {"lash_birge_ratio", number(l.n >= 2, l.birge_ratio)},
                            {"lash_status", !l.valid ? "none" : (l.converged ? "ok" : "not_converged")}};
  }
  return j;
}

ordered_json diagnostics_json(const PipelineDiagnostics& d) {
  ordered_json channels = ordered_json::object();
  ordered_json absent = ordered_json::array();
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    const std::string name(dsp::channel_name(static_cast<dsp::Channel>(c)));
    if (d.present[c]) {
      channels[name] = resampler_json(d.channel[c]);
    } else {
      absent.push_back(name);
    }
  }
  ordered_json j;
  j["frames"] = d.frames;
  j["error_frames"] = d.error_frames;
  j["remote_frames"] = d.remote_frames;
  j["unknown_ids"] = d.unknown_ids;
  j["unbound_frames"] = d.unbound_frames;
  j["decode_failures"] = d.decode_failures;
  j["time_backwards"] = d.time_backwards;
  j["time_glitches"] = d.time_glitches;
  j["time_jumps"] = d.time_jumps;
  j["rows"] = d.rows;
  j["channels"] = channels;
  j["absent_channels"] = absent;
  j["detector"] = detector_json(d.detector);
  j["shuffle"] = {{"status", status_json<estimate::ShuffleStatus>(d.shuffle_status)}, {"skipped", d.shuffle_skipped}};
  j["lash"] = {{"status", status_json<estimate::LashStatus>(d.lash_status)}, {"skipped", d.lash_skipped}};
  j["alignment"] = alignment_json(d.alignment);
  j["rom"] = {{"shuffle_accepted", d.rom_shuffle_accepted},
              {"shuffle_rejected", d.rom_shuffle_rejected},
              {"shuffle_pending", d.rom_shuffle_pending},
              {"lash_accepted", d.rom_lash_accepted},
              {"lash_rejected", d.rom_lash_rejected},
              {"lash_pending", d.rom_lash_pending},
              {"sb_not_in_rom", d.sb_not_in_rom}};
  j["vdv"] = {{"windows", d.vdv_windows}, {"invalid_windows", d.vdv_invalid_windows}};
  j["dlc_mismatches"] = d.dlc_mismatches;
  j["dropped"] = {{"events", d.events_dropped}, {"windows", d.windows_dropped}, {"notices", d.notices_dropped}};
  j["fits"] = {{"deferred", d.fits_deferred}, {"waits", d.fit_waits}};
  return j;
}

}  // namespace dl::pipeline

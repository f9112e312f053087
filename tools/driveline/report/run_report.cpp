#include "run_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include "detect/projection.hpp"
#include "event_plots.hpp"
#include "page.hpp"
#include "report_assets.hpp"
#include "report_json.hpp"

namespace dl::report {
namespace {

using detect::WindowSignal;
using nlohmann::ordered_json;

// Timeline channels, in the blob's order. Speeds on the TIS plane with the tracked gear.
constexpr std::array<std::string_view, 9> timeline_names = {"pedal_pct",   "engine_rpm",   "tis_rpm",
                                                            "tos_tis_rpm", "diff_tis_rpm", "prop_torque_nm",
                                                            "seat_g",      "tcc_state",    "gear"};

ordered_json line_json(const LashLine& l) {
  return {{"slope_deg_per_nm", l.slope_deg_per_nm},
          {"intercept_deg", l.intercept_deg},
          {"torque_lo_nm", rounded(l.torque_lo_nm)},
          {"torque_hi_nm", rounded(l.torque_hi_nm)}};
}

double grid_period_s(const pipeline::Pipeline& p) { return 1.0 / p.config().detector.sample_rate_hz; }

}  // namespace

RunRecorder::RunRecorder(const pipeline::Pipeline& pipeline)
    : pipeline_(&pipeline),
      timeline_(timeline_names.size(), timeline_buckets, grid_period_s(pipeline)),
      vdv_(2, timeline_buckets, grid_period_s(pipeline)) {
  if (!lash_.configure(pipeline.config().lash)) throw std::invalid_argument("report: the pipeline's lash settings");
}

void RunRecorder::observe_row(void* self, const detect::DetectorRow& row, int gear) noexcept {
  auto& r = *static_cast<RunRecorder*>(self);
  const double t_s = static_cast<double>(row.t_ns - r.pipeline_->first_frame_ns()) * 1e-9;
  if (!r.have_row_) r.first_row_s_ = t_s;
  r.have_row_ = true;
  r.last_row_s_ = std::max(r.last_row_s_, t_s);
  const auto v = [&](WindowSignal s) { return row.value[detect::index(s)]; };
  const auto ok = [&](WindowSignal s) { return row.valid[detect::index(s)]; };
  const detect::TisScale k = detect::tis_scale(r.pipeline_->config().detector.ratios, gear);
  const std::array<double, timeline_names.size()> values = {
      v(WindowSignal::pedal_pct),       v(WindowSignal::engine_rpm),        v(WindowSignal::tis_rpm),
      v(WindowSignal::tos_rpm) * k.tos, v(WindowSignal::diff_rpm) * k.road, v(WindowSignal::prop_torque_nm),
      v(WindowSignal::seat_g),          static_cast<double>(row.tcc_state), static_cast<double>(gear)};
  const std::array<bool, timeline_names.size()> valid = {ok(WindowSignal::pedal_pct),
                                                         ok(WindowSignal::engine_rpm),
                                                         ok(WindowSignal::tis_rpm),
                                                         ok(WindowSignal::tos_rpm) && k.tos > 0.0,
                                                         ok(WindowSignal::diff_rpm) && k.road > 0.0,
                                                         ok(WindowSignal::prop_torque_nm),
                                                         ok(WindowSignal::seat_g),
                                                         row.tcc_state >= 0,
                                                         gear > 0};
  r.timeline_.add(t_s, values, valid);
}

void RunRecorder::add_window(const pipeline::VdvWindowResult& w) noexcept {
  const double t_s = static_cast<double>(w.t_end_ns - pipeline_->first_frame_ns()) * 1e-9;
  const std::array<double, 2> values = {w.window.vdv_accel, w.window.twvdv};
  const std::array<bool, 2> valid = {w.window.valid, w.window.valid};
  vdv_.add(t_s, values, valid);
}

void RunRecorder::observe_event(const pipeline::EventResult& r, const detect::EventWindow& w) noexcept {
  try {
    record_event(r, w);
  } catch (...) {  // out of memory: the event's plots are missing, counted, the run goes on
    ++dropped_;
  }
}

void RunRecorder::record_event(const pipeline::EventResult& r, const detect::EventWindow& w) {
  const pipeline::PipelineConfig& cfg = pipeline_->config();
  ordered_json j;
  j["type"] = std::string(detect::to_string(r.event.type));
  j["t_s"] = static_cast<double>(r.event.t_ns - pipeline_->first_frame_ns()) * 1e-9;  // as event_json
  j["gear"] = r.event.gear;
  j["shuffle_status"] = r.shuffle_run ? std::string(estimate::to_string(r.shuffle.status)) : "skipped";
  j["shuffle"] = nullptr;
  const WindowSignal s = pipeline::shuffle_window_signal(r.shuffle_signal);  // the one used (auto picks)
  if (r.shuffle_run && w.trigger < w.size) {
    const ShuffleTrace t = shuffle_trace(w[s].subspan(w.trigger), w.sample_rate_hz, r.shuffle, event_trace_points);
    if (t.valid) {
      j["shuffle"] = {{"signal", std::string(detect::to_string(s))},
                      {"t0_s", t.t0_s},
                      {"dt_s", t.dt_s},
                      {"freq_hz", r.shuffle.freq_hz},
                      {"zeta", r.shuffle.zeta},
                      {"amplitude", rounded(t.amplitude)},
                      {"r2", rounded(r.shuffle.r2, 4)},
                      {"band_hz", ordered_json::array({rounded(t.band_low_hz), rounded(t.band_high_hz)})},
                      {"bandpassed", numbers(t.bandpassed)},
                      {"fit", numbers(t.fit)}};
    }
  }
  j["lash_status"] = r.lash_run ? std::string(estimate::to_string(r.lash.status)) : "not_run";
  j["lash"] = nullptr;
  estimate::LashWindow lw;
  if (lash_torque_.size() < w.size) lash_torque_.resize(w.size);
  if (r.lash_run && pipeline::lash_window(cfg, w, r, lash_torque_, lw)) {
    const estimate::LashEstimate e = lash_.estimate(lw);
    // The same input through the same configuration: anything else means the curves would not be
    // the ones behind the reported value, so none are drawn.
    if (e.status != r.lash.status || e.lash_deg != r.lash.lash_deg) {
      ++lash_mismatches_;
    } else {
      const LashTrace t = lash_trace(e, lash_.displacement_deg(), lash_.filtered_torque_nm(), event_trace_points);
      if (t.valid) {
        j["lash"] = {{"lash_deg", e.lash_deg},
                     {"lash_sigma_deg", e.lash_sigma_deg},
                     {"torque_nm", numbers(t.torque_nm)},
                     {"displacement_deg", numbers(t.displacement_deg)},
                     {"coast", line_json(t.coast)},
                     {"drive", line_json(t.drive)}};
      }
    }
  }
  events_.push_back(std::move(j));
}

ordered_json RunRecorder::data(const ordered_json& analysis, const RunSource& source) const {
  ordered_json j;
  j["format"] = "driveline-run-report";
  j["version"] = 1;
  j["source"] = {{"config", source.config_path},
                 {"dbc", source.dbc_path},
                 {"log", source.log_path},
                 {"lines", source.lines},
                 {"malformed_lines", source.malformed_lines},
                 {"wall_s", source.wall_s},
                 {"grid_rate_hz", pipeline_->config().detector.sample_rate_hz},
                 {"span_s", have_row_ ? ordered_json::array({first_row_s_, last_row_s_}) : ordered_json(nullptr)},
                 {"lash_mismatches", lash_mismatches_},
                 {"events_without_plots", dropped_}};
  j["analysis"] = analysis;
  j["timeline"] = decimated_json(timeline_, std::vector<std::string>(timeline_names.begin(), timeline_names.end()));
  j["vdv"] = decimated_json(vdv_, {"vdv", "twvdv"});
  j["event_plots"] = events_;
  return j;
}

std::string render_run_report(const ordered_json& data) {
  const std::array<PagePart, 5> parts = {
      PagePart{"@@UPLOT_CSS@@", assets::uplot_css(), false}, PagePart{"@@REPORT_CSS@@", assets::report_css(), false},
      PagePart{"@@UPLOT_JS@@", assets::uplot_js()}, PagePart{"@@REPORT_JS@@", assets::report_js()},
      PagePart{"@@DATA@@", script_safe_json(data)}};
  return fill_page(assets::page_template(), parts);
}

}  // namespace dl::report

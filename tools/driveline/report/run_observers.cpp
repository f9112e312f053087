// run_observers.cpp — see run_observers.hpp for the design note.
#include "run_observers.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "config/gears.hpp"

namespace dl::report {
namespace {

void observe_event(void* context, const pipeline::EventResult& r, const detect::EventWindow& w) noexcept {
  const auto& o = *static_cast<RunObservers*>(context);
  if (o.frf != nullptr) collect_frf(*o.frf, r, w);
  if (o.report != nullptr) o.report->observe_event(r, w);
}

}  // namespace

bool configure_frf(FrfCollector& c, double sample_rate_hz, std::size_t segment, std::string_view* error) {
  estimate::FrfConfig fc;
  fc.sample_rate_hz = sample_rate_hz;
  fc.segment_length = segment;
  fc.overlap_samples = segment / 2;
  return c.table.configure(fc, error);
}

void collect_frf(FrfCollector& c, const pipeline::EventResult& r, const detect::EventWindow& w) noexcept {
  if (r.event.type != detect::EventType::ti) return;
  ++c.ti_windows;
  if (r.event.truncated) {
    ++c.truncated;
    return;
  }
  if (!w.clean(detect::WindowSignal::prop_torque_nm) || !w.clean(detect::WindowSignal::seat_g)) {
    ++c.unclean;
    return;
  }
  if (c.table.add(r.event.gear, w[detect::WindowSignal::prop_torque_nm], w[detect::WindowSignal::seat_g]) == 0)
    ++c.refused;
}

// Up to 20 Hz: the shuffle band and the body modes below it; above, the twin and the road add
// nothing to read. Bin 0 (the mean) is left out.
nlohmann::ordered_json frf_json(const FrfCollector& c) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (int g = 1; g <= config::max_gears; ++g) {
    const estimate::FrfResult r = c.table.gear(g)->result();
    if (r.segments == 0) continue;
    nlohmann::ordered_json f = nlohmann::ordered_json::array(), mag = f, coh = f;
    for (std::size_t k = 1; k < r.freq_hz.size() && r.freq_hz[k] <= 20.0; ++k) {
      f.push_back(r.freq_hz[k]);
      mag.push_back(std::isfinite(std::abs(r.h1[k])) ? nlohmann::ordered_json(std::abs(r.h1[k])) : nullptr);
      coh.push_back(std::isfinite(r.coherence[k]) ? nlohmann::ordered_json(r.coherence[k]) : nullptr);
    }
    j[std::to_string(g)] = {{"windows", r.windows},
                            {"segments", r.segments},
                            {"f_hz", std::move(f)},
                            {"h1_mag_g_per_nm", std::move(mag)},
                            {"coherence", std::move(coh)}};
  }
  return j;
}

nlohmann::ordered_json frf_skipped_json(const FrfCollector& c) {
  return {{"ti_windows", c.ti_windows}, {"unclean", c.unclean}, {"truncated", c.truncated}, {"refused", c.refused}};
}

void attach(pipeline::Pipeline& p, RunObservers& o) noexcept {
  if (o.report != nullptr) p.set_row_observer(&RunRecorder::observe_row, o.report);
  if (o.frf != nullptr || o.report != nullptr) p.set_event_window_observer(&observe_event, &o);
}

nlohmann::ordered_json run_report_data(const RunRecorder& recorder, const FrfCollector& frf,
                                       const nlohmann::ordered_json& analysis, const RunSource& source) {
  nlohmann::ordered_json data = recorder.data(analysis, source);
  data["frf"] = frf_json(frf);
  data["frf_skipped"] = frf_skipped_json(frf);
  return data;
}

}  // namespace dl::report

// detect_helpers.hpp — synthetic grid rows for the detector tests.
//
// A Scene describes each signal as a function of time; row_at() samples it on the 500 Hz grid the
// way the pipeline would hand it to the detector: speeds as measured, each on its own shaft (the
// differential and wheel speeds chosen so that, projected in the scene's ratio, they equal TIS).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include "detect/event_detector.hpp"

namespace dl::detect::test {

inline constexpr double fs_hz = 500.0;
inline constexpr double final_drive = 3.55;

struct Scene {
  double duration_s = 10.0;
  std::function<double(double)> pedal = [](double) { return 0.0; };
  std::function<double(double)> engine_torque = [](double) { return -20.0; };
  std::function<double(double)> prop_torque = [](double) { return -50.0; };
  std::function<double(double)> tis = [](double) { return 2000.0; };
  std::function<double(double)> engine = {};  // default: equal to TIS (locked)
  std::function<double(double)> seat = [](double) { return 0.0; };
  std::function<int(double)> gear = [](double) { return 3; };
  std::function<bool(double)> valid = [](double) { return true; };  // all signals valid at t
  double ratio = 2.146;                                             // TOS = TIS / ratio unless tos_ratio overrides
  std::function<double(double)> tos_ratio = {};
  bool has_pedal = true;
};

inline std::array<bool, window_signal_count> all_present(bool pedal = true) {
  std::array<bool, window_signal_count> p{};
  p.fill(true);
  p[index(WindowSignal::pedal_pct)] = pedal;
  return p;
}

inline DetectorRow row_at(const Scene& s, double t) {
  DetectorRow r;
  r.t_ns = std::llround(t * 1e9);
  const bool ok = s.valid(t);
  const double tis = s.tis(t);
  const double ratio = s.tos_ratio ? s.tos_ratio(t) : s.ratio;
  r.value[index(WindowSignal::pedal_pct)] = s.pedal(t);
  r.value[index(WindowSignal::engine_torque_nm)] = s.engine_torque(t);
  r.value[index(WindowSignal::prop_torque_nm)] = s.prop_torque(t);
  r.value[index(WindowSignal::engine_rpm)] = s.engine ? s.engine(t) : tis;
  r.value[index(WindowSignal::tis_rpm)] = tis;
  r.value[index(WindowSignal::tos_rpm)] = tis / ratio;
  r.value[index(WindowSignal::diff_rpm)] = tis / (s.ratio * final_drive);
  r.value[index(WindowSignal::wheel_rpm)] = tis / (s.ratio * final_drive);
  r.value[index(WindowSignal::seat_g)] = s.seat(t);
  r.valid.fill(ok);
  if (!s.has_pedal) r.valid[index(WindowSignal::pedal_pct)] = false;
  r.gear_channel = s.gear(t);
  r.gear_channel_valid = ok;
  return r;
}

inline DetectorConfig test_config() {
  DetectorConfig c;
  c.sample_rate_hz = fs_hz;
  c.ratios.gear = {4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1.0, 0.854, 0.689, 0.636};
  c.ratios.final_drive = final_drive;
  return c;
}

struct Run {
  std::vector<Event> events;
  std::vector<std::vector<double>> tis_windows;  // the TIS signal of each completed window
  std::vector<std::size_t> triggers;
  DetectorCounters counters;
};

inline Run run(const Scene& s, const DetectorConfig& c, bool pedal_present = true) {
  EventDetector d;
  d.configure(c, all_present(pedal_present));
  Run out;
  const auto keep = [&] {
    out.events.push_back(d.event());
    const auto tis = d.window()[WindowSignal::tis_rpm];
    out.tis_windows.emplace_back(tis.begin(), tis.end());
    out.triggers.push_back(d.window().trigger);
  };
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * fs_hz));
  for (std::size_t i = 0; i < n; ++i) {
    if (d.process(row_at(s, static_cast<double>(i) / fs_hz))) keep();
  }
  while (d.finish()) keep();
  out.counters = d.counters();
  return out;
}

// A pedal that moves from 0 to `level` at `rate` per second from t_on, and back at t_off.
inline std::function<double(double)> pedal_pulse(double t_on, double t_off, double level = 35.0, double rate = 400.0) {
  return [=](double t) {
    const double up = std::clamp((t - t_on) * rate, 0.0, level);
    const double down = std::clamp((t - t_off) * rate, 0.0, level);
    return t < t_off ? up : std::max(0.0, std::min(up, level) - down);
  };
}

}  // namespace dl::detect::test

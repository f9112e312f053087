// Event detector on synthetic grid rows: Eq. 8 classification and timing, the torque fallback,
// gear tracking and rejections, window capture, and each per-event metric against a value the
// test computes independently from the scene.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "detect_helpers.hpp"

using namespace dl::detect;
using namespace dl::detect::test;

namespace {

constexpr double tol_s = 0.5e-3;

double t_s(const Event& e) { return static_cast<double>(e.t_ns) * 1e-9; }

}  // namespace

TEST_CASE("a constant pedal gives no events and counts nothing as rejected") {
  Scene s;
  s.pedal = [](double) { return 0.0; };
  const Run r = run(s, test_config());
  CHECK(r.events.empty());
  CHECK(r.counters.triggers_ti + r.counters.triggers_to + r.counters.triggers_sb == 0);
  CHECK(r.counters.rows == 5000);
  CHECK(r.counters.rejected_shift + r.counters.rejected_no_gear + r.counters.rejected_truncated == 0);
}

TEST_CASE("tip-in and tip-out more than 1 s apart are a TI and a TO at the interpolated crossings") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 5.0);
  const Run r = run(s, test_config());
  REQUIRE(r.events.size() == 2);
  CHECK(r.events[0].type == EventType::ti);
  CHECK(t_s(r.events[0]) == Approx(2.0 + 5.0 / 400.0).margin(tol_s));
  CHECK(r.events[1].type == EventType::to);
  CHECK(t_s(r.events[1]) == Approx(5.0 + (35.0 - 4.0) / 400.0).margin(tol_s));
  CHECK(r.events[0].gear == 3);
  CHECK(r.counters.triggers_ti == 1);
  CHECK(r.counters.triggers_to == 1);
  CHECK(r.events[0].source == TriggerSource::pedal);
}

TEST_CASE("a 0.3 s pedal stab is one SB stamped at its tip-in, its release inside the window") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 2.3, 50.0);
  const Run r = run(s, test_config());
  REQUIRE(r.events.size() == 1);
  const Event& e = r.events[0];
  CHECK(e.type == EventType::sb);
  CHECK(t_s(e) == Approx(2.0 + 5.0 / 400.0).margin(tol_s));
  CHECK(static_cast<double>(e.release_ns) * 1e-9 == Approx(2.3 + 46.0 / 400.0).margin(tol_s));
  CHECK(r.counters.triggers_sb == 1);
  CHECK(r.counters.triggers_ti == 0);
  CHECK(r.counters.triggers_to == 0);
}

TEST_CASE("the SB rule is TI then TO within sb_max_s, not a fixed pulse length") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 2.9, 20.0);  // crossings 2.0125 and ~2.94: 0.93 s apart
  const Run stab = run(s, test_config());
  REQUIRE(stab.events.size() == 1);
  CHECK(stab.events[0].type == EventType::sb);
  DetectorConfig c = test_config();
  c.sb_max_s = 0.8;
  const Run split = run(s, c);
  REQUIRE(split.events.size() == 2);
  CHECK(split.events[0].type == EventType::ti);
  CHECK(split.events[1].type == EventType::to);
}

TEST_CASE("pedal noise around the threshold inside the hysteresis does not re-trigger") {
  Scene s;
  // Rests at 4.5 % with +-0.4 % ripple after a tip-in to 4.5 %: between off (4) and on (5).
  s.pedal = [](double t) { return t < 2.0 ? 0.0 : 6.0 + 1.5 * std::sin(2.0 * std::numbers::pi * 7.0 * t); };
  const Run r = run(s, test_config());
  CHECK(r.counters.triggers_ti + r.counters.triggers_sb == 1);
  CHECK(r.counters.triggers_to == 0);
}

TEST_CASE("without a pedal the torque trigger of torqtrigz finds TI and TO") {
  Scene s;
  s.has_pedal = false;
  // -30 Nm coast, ramp at 1000 Nm/s to 250 Nm at t = 2, back down at t = 6.
  s.engine_torque = [](double t) {
    const double up = std::clamp((t - 2.0) * 1000.0, 0.0, 280.0);
    const double down = std::clamp((t - 6.0) * 1000.0, 0.0, 280.0);
    return -30.0 + up - down;
  };
  DetectorConfig c = test_config();
  c.use_pedal = false;
  const Run r = run(s, c, false);
  REQUIRE(r.events.size() == 2);
  CHECK(r.events[0].type == EventType::ti);
  CHECK(r.events[0].source == TriggerSource::torque);
  // The torque itself crosses 15 Nm at 2.045 s; the boxcar's delay is taken out.
  CHECK(t_s(r.events[0]) == Approx(2.045).margin(2e-3));
  CHECK(r.events[1].type == EventType::to);
  CHECK(t_s(r.events[1]) == Approx(6.0 + 245.0 / 1000.0).margin(2e-3));
}

TEST_CASE("an event soon after a gear change, or with a shift inside its window, is rejected and counted") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  SECTION("shift 0.2 s before the tip-in") {
    s.gear = [](double t) { return t < 1.8 ? 4 : 3; };
    const Run r = run(s, test_config());
    REQUIRE(r.events.size() == 1);  // only the TO, 4 s later
    CHECK(r.events[0].type == EventType::to);
    CHECK(r.counters.rejected_shift == 1);
    CHECK(r.counters.gear_changes == 1);
  }
  SECTION("shift inside the window") {
    s.gear = [](double t) { return t < 3.0 ? 3 : 4; };
    s.tos_ratio = [](double t) { return t < 3.0 ? 2.146 : 1.769; };
    const Run r = run(s, test_config());
    REQUIRE(r.events.size() == 1);
    CHECK(r.events[0].gear == 4);
    CHECK(r.counters.rejected_shift == 1);
  }
  SECTION("no gear (neutral reported as 0)") {
    s.gear = [](double) { return 0; };
    DetectorConfig c = test_config();
    c.gear_source = GearSource::channel;  // automatic would take the gear from TIS/TOS
    const Run r = run(s, c);
    CHECK(r.events.empty());
    CHECK(r.counters.rejected_no_gear == 2);
  }
}

TEST_CASE("TIS/TOS leaving the gear ratio inside a window rejects the event") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  s.tos_ratio = [](double t) { return t > 2.5 && t < 3.0 ? 1.9 : 2.146; };  // a slipping clutch pack
  const Run r = run(s, test_config());
  CHECK(r.counters.rejected_ratio == 1);
  REQUIRE(r.events.size() == 1);
  CHECK(r.events[0].type == EventType::to);
}

TEST_CASE("the gear follows TIS/TOS when there is no gear channel") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  s.ratio = 1.52;  // fifth
  s.gear = [](double) { return 0; };
  DetectorConfig c = test_config();
  c.gear_source = GearSource::ratio;
  const Run r = run(s, c);
  REQUIRE(r.events.size() == 2);
  CHECK(r.events[0].gear == 5);
}

TEST_CASE("overlapping events beyond the capture slots are rejected as busy, a cut-off window as truncated") {
  Scene s;
  s.duration_s = 4.0;
  s.pedal = pedal_pulse(1.0, 2.5);  // TI at 1.01, TO at 2.58: windows overlap
  DetectorConfig c = test_config();
  c.max_captures = 1;
  const Run r = run(s, c);
  CHECK(r.counters.rejected_busy == 1);
  REQUIRE(r.events.size() == 1);
  CHECK(r.events[0].type == EventType::ti);
  s.duration_s = 2.0;  // TI at 1.01 s settled at 2.01 s: after the end, so its type is unknown
  const Run cut = run(s, test_config());
  CHECK(cut.events.empty());
  CHECK(cut.counters.rejected_truncated == 1);
  s.duration_s = 3.6;  // the TO at 2.58 s is known but its window is cut short: still an event
  const Run part = run(s, test_config());
  REQUIRE(part.events.size() == 2);
  CHECK_FALSE(part.events[0].truncated);
  CHECK(part.events[1].truncated);
  CHECK(part.events[1].type == EventType::to);
  CHECK(part.counters.truncated_events == 1);
  CHECK(part.tis_windows[1].size() < part.tis_windows[0].size());
}

TEST_CASE("a gap in the data stops the trigger, and a window with invalid samples is flagged") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  s.valid = [](double t) { return !(t > 2.5 && t < 2.7); };
  const Run r = run(s, test_config());
  CHECK(r.counters.rows_without_trigger == Approx(100).margin(2));
  REQUIRE(r.events.size() == 2);
  CHECK(r.counters.windows_with_invalid == 1);
  // Its speed metrics are invalid (max_invalid_samples = 0); the TO's are fine.
  CHECK_FALSE(r.events[0].pp_rpm[1].valid);
  CHECK(r.events[1].pp_rpm[1].valid);
}

TEST_CASE("the window holds pre_s before and post_s after the trigger, TIS unchanged") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  s.tis = [](double t) { return 1500.0 + 10.0 * t; };
  const DetectorConfig c = test_config();
  const Run r = run(s, c);
  REQUIRE(r.events.size() == 2);
  const auto& w = r.tis_windows[0];
  CHECK(w.size() == static_cast<std::size_t>(std::llround((c.pre_s + c.post_s) * fs_hz)));
  CHECK(r.triggers[0] == static_cast<std::size_t>(std::llround(c.pre_s * fs_hz)));
  // The trigger sample is the first grid row at or after the crossing (2.0125 s -> row 2.014).
  CHECK(w[r.triggers[0]] == Approx(1500.0 + 10.0 * 2.014).epsilon(1e-12));
  CHECK(w.front() == Approx(1500.0 + 10.0 * (2.014 - c.pre_s)).epsilon(1e-12));
}

TEST_CASE("peak-to-peak shuffle of a damped oscillation matches the oscillation's own peak-to-peak") {
  constexpr double t0 = 2.0125;
  constexpr double amp = 40.0, sigma = 1.5, f = 3.4;
  const auto osc = [=](double t) {
    const double tau = t - t0;
    return tau > 0.0 ? amp * std::exp(-sigma * tau) * std::sin(2.0 * std::numbers::pi * f * tau) : 0.0;
  };
  Scene s;
  s.pedal = pedal_pulse(2.0, 8.0);
  s.tis = [=](double t) { return 2000.0 + osc(t); };
  s.seat = [=](double t) { return 0.002 * osc(t); };
  const Run r = run(s, test_config());
  REQUIRE(!r.events.empty());
  double lo = 0.0, hi = 0.0;
  for (double t = t0; t < t0 + 1.5; t += 1e-4) {
    lo = std::min(lo, osc(t));
    hi = std::max(hi, osc(t));
  }
  const Event& e = r.events[0];
  REQUIRE(e.pp_rpm[static_cast<std::size_t>(SpeedChannel::tis)].valid);
  CHECK(e.pp_rpm[static_cast<std::size_t>(SpeedChannel::tis)].value == Approx(hi - lo).epsilon(0.08));
  CHECK(e.pp_seat_g.value == Approx(0.002 * (hi - lo)).epsilon(0.08));
  // A steady signal has (almost) no band-passed peak-to-peak.
  Scene quiet;
  quiet.pedal = pedal_pulse(2.0, 8.0);
  const Run q = run(quiet, test_config());
  REQUIRE(!q.events.empty());
  CHECK(q.events[0].pp_rpm[1].value < 1e-6);
}

TEST_CASE("slip factor is the integral of engine - TIS, the class follows it and the flare") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 8.0);
  const DetectorConfig c = test_config();
  const auto tcc_for = [&](double flare_rpm, TccClass expected, double expected_slip) {
    s.engine = [=](double t) { return 2000.0 + (t > 2.0 ? flare_rpm : 0.0); };
    const Run r = run(s, c);
    REQUIRE(!r.events.empty());
    const Event& e = r.events[0];
    CHECK(e.tcc == expected);
    REQUIRE(e.slip_factor_rpm_s.valid);
    CHECK(e.slip_factor_rpm_s.value == Approx(expected_slip).margin(1e-9));
    CHECK(e.peak_flare_rpm.value == Approx(flare_rpm).margin(1e-9));
  };
  tcc_for(0.0, TccClass::locked, 0.0);
  tcc_for(50.0, TccClass::controlled_slip, 50.0 * c.metric_window_s);  // 2.5 % of TIS
  tcc_for(200.0, TccClass::open, 200.0 * c.metric_window_s);           // 10 % of TIS
}

TEST_CASE("damper wind-up oscillation in the flare is still a locked clutch") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 8.0);
  s.engine = [](double t) {
    return 2000.0 + (t > 2.0 ? 25.0 * std::sin(2.0 * std::numbers::pi * 3.4 * (t - 2.0)) : 0.0);
  };
  const Run r = run(s, test_config());
  REQUIRE(!r.events.empty());
  CHECK(r.events[0].tcc == TccClass::locked);
}

TEST_CASE("torque ramp rate is the 10-90 % slope, peak torque the extreme after the trigger") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  s.engine_torque = [](double t) {
    return -20.0 + std::clamp((t - 2.05) * 800.0, 0.0, 320.0) - std::clamp((t - 6.05) * 1500.0, 0.0, 320.0);
  };
  s.prop_torque = [](double t) {
    return -50.0 + std::clamp((t - 2.1) * 2000.0, 0.0, 750.0) - std::clamp((t - 6.1) * 3000.0, 0.0, 750.0);
  };
  const Run r = run(s, test_config());
  REQUIRE(r.events.size() == 2);
  const Event& ti = r.events[0];
  REQUIRE(ti.requested_ramp_nm_s.valid);
  CHECK(ti.requested_ramp_nm_s.value == Approx(800.0).epsilon(0.03));
  CHECK(ti.measured_ramp_nm_s.value == Approx(2000.0).epsilon(0.03));
  CHECK(ti.peak_torque_nm.value == Approx(700.0).epsilon(0.01));
  CHECK(ti.peak_engine_torque_nm.value == Approx(300.0).epsilon(0.01));
  const Event& to = r.events[1];
  CHECK(to.requested_ramp_nm_s.value == Approx(-1500.0).epsilon(0.03));
  CHECK(to.measured_ramp_nm_s.value == Approx(-3000.0).epsilon(0.03));
  // The zero-phase low-pass rings slightly at the ramp's corner (~0.2 % of the 800 Nm step).
  CHECK(to.peak_torque_nm.value == Approx(-50.0).margin(2.0));
}

TEST_CASE("lash crossings: coast-to-drive impacts at the differential, drive-to-coast at the transmission") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  // Coast -60 Nm, 60 ms flat at zero (free play), then drive contact at +400 Nm; back at t = 6.
  s.prop_torque = [](double t) {
    if (t < 2.1) return -60.0;
    if (t < 2.16) return 0.0;
    if (t < 6.1) return 400.0;
    if (t < 6.2) return 0.0;
    return -60.0;
  };
  const Run r = run(s, test_config());
  REQUIRE(r.events.size() == 2);
  CHECK(r.events[0].lash_crossings == 1);
  CHECK(r.events[0].impact_side == ImpactSide::differential);
  CHECK(r.events[1].lash_crossings == 1);
  CHECK(r.events[1].impact_side == ImpactSide::transmission);
}

TEST_CASE("an SB with four crossings and one lash entry without crossing (Fig. 12)") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 2.4, 50.0);
  struct Seg {
    double until;
    double nm;
  };
  // coast, flat, drive, flat, coast, flat, drive, flat, coast, flat, coast (entry, no crossing)
  static const Seg segs[] = {{2.10, -80}, {2.15, 0}, {2.40, 500},  {2.46, 0}, {2.70, -200}, {2.76, 0},
                             {3.00, 250}, {3.06, 0}, {3.30, -120}, {3.36, 0}, {9.0, -100}};
  s.prop_torque = [](double t) {
    for (const Seg& g : segs) {
      if (t < g.until) return g.nm;
    }
    return -100.0;
  };
  const Run r = run(s, test_config());
  REQUIRE(r.events.size() == 1);
  CHECK(r.events[0].type == EventType::sb);
  CHECK(r.events[0].lash_crossings == 4);
  CHECK(r.events[0].lash_entries == 1);
  CHECK(r.events[0].impact_side == ImpactSide::differential);
}

TEST_CASE("without a prop-shaft torque the lash metrics are unknown, not zero") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 6.0);
  EventDetector d;
  auto present = all_present();
  present[index(WindowSignal::prop_torque_nm)] = false;
  d.configure(test_config(), present);
  std::vector<Event> events;
  for (int i = 0; i < 5000; ++i) {
    if (d.process(row_at(s, i / fs_hz))) events.push_back(d.event());
  }
  REQUIRE(events.size() == 2);
  CHECK(events[0].lash_crossings == -1);
  CHECK(events[0].impact_side == ImpactSide::unknown);
  CHECK_FALSE(events[0].peak_torque_nm.valid);
  CHECK(events[0].peak_engine_torque_nm.valid);
}

TEST_CASE("saturated sensors: a clipped TIS and seat channel still give finite metrics") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 8.0);
  s.tis = [](double t) { return std::min(16383.75, 16300.0 + 200.0 * std::sin(2.0 * std::numbers::pi * 3.4 * t)); };
  s.seat = [](double t) { return std::clamp(5.0 * std::sin(2.0 * std::numbers::pi * 3.4 * t), -3.34, 3.34); };
  const Run r = run(s, test_config());
  REQUIRE(!r.events.empty());
  for (const Metric& m : r.events[0].pp_rpm) CHECK(std::isfinite(m.value));
  CHECK(r.events[0].pp_seat_g.value <= 2 * 3.34 * 1.2);
  CHECK(std::isfinite(r.events[0].slip_factor_rpm_s.value));
}

TEST_CASE("bad detector settings are refused with every problem named") {
  DetectorConfig c = test_config();
  c.pedal_off_pct = 8.0;
  c.post_s = 0.5;
  const auto problems = validate(c);
  CHECK(problems.size() >= 2);
  EventDetector d;
  CHECK_THROWS_WITH(d.configure(c, all_present()), Catch::Contains("pedal_off_pct") && Catch::Contains("post_s"));
}

TEST_CASE("projection to the TIS plane and the gear from TIS/TOS") {
  DrivelineRatios r = test_config().ratios;
  CHECK(r.valid());
  const TisScale k = tis_scale(r, 3);
  CHECK(k.tos == 2.146);
  CHECK(k.road == Approx(2.146 * 3.55));
  CHECK_FALSE(tis_scale(r, 0).valid());
  CHECK_FALSE(tis_scale(r, 11).valid());
  CHECK(gear_from_speeds(r, 2000.0, 2000.0 / 1.769, 0.04, 100.0) == 4);
  CHECK(gear_from_speeds(r, 2000.0, 2000.0 / 1.65, 0.04, 100.0) == 0);  // between 4th and 5th
  CHECK(gear_from_speeds(r, 200.0, 50.0, 0.04, 100.0) == 0);            // too slow to tell
  r.final_drive = 0.0;
  CHECK_FALSE(r.valid());
}

TEST_CASE("the detector projects TOS, differential and wheel speeds onto the TIS plane with its gear") {
  Scene s;
  s.pedal = pedal_pulse(2.0, 8.0);
  s.tis = [](double t) { return 2000.0 + 30.0 * std::sin(2.0 * std::numbers::pi * 3.4 * t); };
  const DetectorConfig c = test_config();
  const TisScale k = tis_scale(c.ratios, 3);
  const auto check_window = [&](const DetectorConfig& config) {
    EventDetector d;
    d.configure(config, all_present());
    const auto n = static_cast<std::size_t>(std::llround(s.duration_s * fs_hz));
    std::vector<DetectorRow> rows;
    for (std::size_t i = 0; i < n; ++i) rows.push_back(row_at(s, static_cast<double>(i) / fs_hz));
    for (std::size_t i = 0; i < n; ++i) {
      if (!d.process(rows[i])) continue;
      const EventWindow& w = d.window();
      const std::size_t first = i + 1 - w.size;  // the window ends with this row
      REQUIRE(w.size > 100);
      for (std::size_t j = 0; j < w.size; ++j) {
        const DetectorRow& r = rows[first + j];
        CHECK(w[WindowSignal::tos_rpm][j] == r.value[index(WindowSignal::tos_rpm)] * k.tos);
        CHECK(w[WindowSignal::diff_rpm][j] == r.value[index(WindowSignal::diff_rpm)] * k.road);
        CHECK(w[WindowSignal::wheel_rpm][j] == r.value[index(WindowSignal::wheel_rpm)] * k.road);
        CHECK(w[WindowSignal::tis_rpm][j] == r.value[index(WindowSignal::tis_rpm)]);
      }
      return true;
    }
    return false;
  };
  SECTION("with the reported gear") { CHECK(check_window(c)); }
  SECTION("with the gear tracked from TIS/TOS when the channel reports neutral") {
    s.gear = [](double) { return 0; };
    CHECK(check_window(c));  // automatic: the gear from TIS/TOS, held for the next row's projection
  }
}

// The replay (issue 10 step 1): a recording the twin made itself, replayed through the same vehicle
// file, must come back to within sensor noise; through a different vehicle it must not.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bundled_configs.hpp"
#include "can/dbc.hpp"
#include "explain/replay.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

using namespace dl;
using explain::Trace;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

using bundled::analyzer;
using bundled::vehicle;

// Four tip-ins with their tip-outs in 4th gear from 60 km/h on a level road, default sensors.
const std::string scenario_text =
    "name: replay_check\nduration_s: 24\ngear: 4\nstart_speed_kph: 62\nseed: 5\ncalibration: normal\n"
    "profile:\n  type: pedal\n"
    "  t_s:   [0, 1, 1.1, 4, 4.1, 7, 7.1, 10, 10.1, 13, 13.1, 16, 16.1, 19, 19.1, 24]\n"
    "  value: [0, 0, 0.3, 0.3, 0, 0, 0.4, 0.4, 0, 0, 0.25, 0.25, 0, 0, 0.35, 0.35]\n";

std::vector<can::CanFrame> record(const twin::VehicleParams& p) {
  const twin::ScenarioRun run = twin::load_scenario_text(scenario_text, "replay_check.yaml", p);
  twin::Recorder rec(run, analyzer().dbc);
  std::vector<can::CanFrame> frames;
  (void)rec.run([&](const can::CanFrame& f) { frames.push_back(f); });
  return frames;
}

const std::vector<can::CanFrame>& recording() {
  static const std::vector<can::CanFrame> frames = record(vehicle());
  return frames;
}

const char* name(std::size_t t) { return explain::trace_name(static_cast<Trace>(t)).data(); }

void print(const char* label, const std::array<explain::TraceFit, explain::trace_count>& fit) {
  for (std::size_t t = 0; t < explain::trace_count; ++t) {
    const auto& f = fit[t];
    std::printf("%-10s %-16s nrmse %7.4f  rms residual %9.4f  rms signal %9.4f  offset %8.4f  n %zu\n", label, name(t),
                f.nrmse, f.rms_residual, f.rms_signal, f.rms_offset, f.samples);
  }
}

// The sensor noise as the grid sees it, measured independently of the replay: the same scenario
// and seed (same bus phases, same ECU) recorded with noise-free sensors, read by the same
// pipeline; recorded - noise-free is then the noise alone.
std::array<double, explain::trace_count> noise_rms(const explain::Replay& noisy) {
  twin::VehicleParams quiet = vehicle();
  twin::SensorsSection& s = quiet.sensors;
  s.prop_torque_noise_nm = s.seat_accel_noise_mps2 = s.long_accel_noise_mps2 = 0.0;
  s.engine_pitch_error_rms = s.tis_pitch_error_rms = s.tos_pitch_error_rms = 0.0;
  s.diff_pitch_error_rms = s.wheel_pitch_error_rms = 0.0;
  const explain::Replay clean = explain::replay_frames(record(quiet), "quiet", analyzer(), vehicle());
  REQUIRE(clean.recorded.t0_ns == noisy.recorded.t0_ns);
  explain::Replay diff = noisy;
  diff.simulated = clean.recorded;
  for (auto& v : diff.simulated.value) v.resize(noisy.recorded.size(), std::nan(""));
  const auto fit = explain::fit_over_events(diff);
  std::array<double, explain::trace_count> out{};
  for (std::size_t t = 0; t < explain::trace_count; ++t) out[t] = fit[t].rms_residual;
  return out;
}

}  // namespace

// The check, with the metric: over the events' windows (0.5 s before to 3 s after each
// trigger), the rms of recorded - replayed, each window less its mean, against the rms of the
// sensor noise measured the same way (noise_rms). The recording carries that noise and the
// replay does not, so a perfect replay scores 1.0; the bound is 1.5 (the replay reads a torque
// request quantised to 0.5 Nm and sampled every 10 ms). NRMSE bounds beside it.
TEST_CASE("replay: the twin's own recording comes back within sensor noise", "[explain][replay]") {
  const explain::Replay r = explain::replay_frames(recording(), "replay_check", analyzer(), vehicle());
  REQUIRE(r.torque_input);
  REQUIRE(r.simulated.size() == r.recorded.size());
  CHECK(r.simulated.t0_ns == r.recorded.t0_ns);
  CHECK(r.simulated.rate_hz == r.recorded.rate_hz);
  REQUIRE(r.events.size() == 7);  // four tip-ins, three tip-outs
  CHECK(r.input.scenario.gear == 4);
  CHECK(r.input.scenario.gear_schedule.empty());
  CHECK(std::abs(r.input.scenario.start_speed_kph - 62.0) < 0.5);
  CHECK(r.input_advance_fitted);
  CHECK(r.input_advance_s >= 0.0);
  CHECK(r.input_advance_s <= 0.010);  // one cycle of ECM_EngineSpeedTorque

  const auto fit = explain::fit_over_events(r);
  const auto noise = noise_rms(r);
  print("replay", fit);
  for (std::size_t t = 0; t < explain::trace_count; ++t) std::printf("noise  %-16s rms %9.4f\n", name(t), noise[t]);
  struct Bound {
    Trace trace;
    double nrmse;
  };
  for (const Bound b : {Bound{Trace::tis_rpm, 0.005}, Bound{Trace::tos_rpm, 0.005}, Bound{Trace::prop_torque_nm, 0.03},
                        Bound{Trace::seat_accel_mps2, 0.06}}) {
    const explain::TraceFit& f = fit[explain::index(b.trace)];
    INFO(name(explain::index(b.trace)) << ": rms residual " << f.rms_residual << ", noise "
                                       << noise[explain::index(b.trace)] << ", nrmse " << f.nrmse);
    REQUIRE(f.samples > 10000);
    CHECK(noise[explain::index(b.trace)] > 0.0);
    CHECK(f.rms_residual <= 1.5 * noise[explain::index(b.trace)]);
    CHECK(f.nrmse <= b.nrmse);
  }
}

// The replay must tell a wrong vehicle: without the drive/coast stiffness asymmetry the recording
// had, the coast (TO) shuffle is off in frequency, and the TO-event residual of the speeds grows
// well past the noise, more than the TI-event residual does (the asymmetry's signature).
TEST_CASE("replay: a vehicle without the recording's stiffness asymmetry misfits the TO events", "[explain][replay]") {
  twin::VehicleParams symmetric = vehicle();
  symmetric.effects.stiffness_asymmetry = false;
  const explain::Replay same = explain::replay_frames(recording(), "replay_check", analyzer(), vehicle());
  const explain::Replay wrong = explain::replay_frames(recording(), "replay_check", analyzer(), symmetric);
  const auto same_to = explain::fit_over_events(same, detect::EventType::to);
  const auto wrong_to = explain::fit_over_events(wrong, detect::EventType::to);
  const auto same_ti = explain::fit_over_events(same, detect::EventType::ti);
  const auto wrong_ti = explain::fit_over_events(wrong, detect::EventType::ti);
  print("same TO", same_to);
  print("sym TO", wrong_to);
  for (Trace t : {Trace::tis_rpm, Trace::tos_rpm}) {
    const std::size_t i = explain::index(t);
    INFO(name(i) << ": TO residual " << same_to[i].rms_residual << " -> " << wrong_to[i].rms_residual
                 << ", TI residual " << same_ti[i].rms_residual << " -> " << wrong_ti[i].rms_residual);
    CHECK(wrong_to[i].rms_residual > 2.5 * same_to[i].rms_residual);
    CHECK(wrong_to[i].nrmse > 2.5 * same_to[i].nrmse);
    CHECK(wrong_to[i].rms_residual / same_to[i].rms_residual > wrong_ti[i].rms_residual / same_ti[i].rms_residual);
  }
}

TEST_CASE("replay: a log that cannot be replayed is refused naming the file", "[explain][replay]") {
  std::vector<can::CanFrame> few(recording().begin(), recording().begin() + 20);
  try {
    (void)explain::replay_frames(few, "short.log", analyzer(), vehicle());
    FAIL("replayed 20 frames");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("short.log: replay:") == 0);
  }
  CHECK_THROWS_WITH(explain::replay_log("/nonexistent/x.log", analyzer(), vehicle()),
                    Catch::Matchers::Contains("/nonexistent/x.log"));
}

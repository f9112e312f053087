// bench_twin.cpp — real-time factor of the digital twin: simulated seconds per second of one core.
//
// The target is >= 1000x at the default step (integration.step_s of config/vehicle.yaml,
// 0.5 ms). The counter `rtf` is simulated time over the benchmark's CPU time (Google Benchmark
// divides a kIsRate counter by CPU time unless real time is asked for), so a busy machine does
// not hide or flatter the figure; `rtf_wall` uses real time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "can/candump.hpp"
#include "can/dbc.hpp"
#include "twin/modal.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"
#include "twin/simulator.hpp"

namespace {

dl::twin::VehicleParams vehicle() {
  return dl::twin::load_vehicle_yaml(std::string(DRIVELINE_SOURCE_DIR) + "/config/vehicle.yaml");
}

// Repeated tip-in, tip-out and stab every 6 s, so lash crossings and clutch slip are exercised.
double pedal_at(double t_s) {
  const double phase = std::fmod(t_s, 6.0);
  if (phase < 2.5) return 0.35;
  if (phase > 4.0 && phase < 4.6) return 0.6;
  return 0.0;
}

void run(benchmark::State& state, dl::twin::VehicleParams p, bool observe_every_2ms) {
  dl::twin::Simulator sim(p, 3);
  sim.initialise(56.0 / 3.6, 50.0);
  const auto steps_per_s = static_cast<long>(std::lround(1.0 / sim.step_s()));
  const long obs_every = std::lround(2e-3 / sim.step_s());
  double checksum = 0.0;
  double simulated_s = 0.0;
  for (auto _ : state) {
    for (long i = 0; i < steps_per_s; ++i) {
      sim.set_pedal(pedal_at(sim.time_s()));
      sim.step();
      if (observe_every_2ms && i % obs_every == 0) checksum += sim.observe().seat_accel_mps2;
    }
    simulated_s += 1.0;
    if (sim.time_s() > 600.0) sim.initialise(56.0 / 3.6, 50.0);  // keep speed and gear plausible
  }
  benchmark::DoNotOptimize(checksum);
  state.counters["rtf"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["step_us"] = sim.step_s() * 1e6;
  state.SetLabel("step " + std::to_string(sim.step_s() * 1e3) + " ms");
}

void BM_twin_2wd(benchmark::State& state) { run(state, vehicle(), false); }
void BM_twin_2wd_observed(benchmark::State& state) { run(state, vehicle(), true); }
void BM_twin_4wd_observed(benchmark::State& state) {
  auto p = vehicle();
  p.effects.awd_split = true;
  run(state, p, true);
}
// The whole `driveline sim` path: scenario, sensors, DBC encoding of ~1670 frames/s and
// candump formatting and writing (to /dev/null), for a 60 s Table 2 run.
void BM_twin_recording(benchmark::State& state) {
  const auto vehicle_params = vehicle();
  const std::string src = DRIVELINE_SOURCE_DIR;
  const auto run_spec = dl::twin::load_scenario(src + "/config/scenarios/road_g3_56.yaml", vehicle_params);
  const auto parsed = dl::can::parse_dbc_file(src + "/dbc/vehicle.dbc");
  double simulated_s = 0.0;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    dl::twin::Recorder recorder(run_spec, *parsed.database);
    dl::can::CandumpWriter writer("/dev/null");
    const auto st = recorder.run([&](const dl::can::CanFrame& f) { writer.write(f, "can0"); });
    writer.close();
    simulated_s += st.duration_s;
    frames += st.frames;
  }
  state.counters["rtf"] = benchmark::Counter(simulated_s, benchmark::Counter::kIsRate);
  state.counters["frames_per_sim_s"] = static_cast<double>(frames) / simulated_s;
  state.SetLabel("step 0.5 ms, writing the recording");
}

void BM_twin_modes_one_gear(benchmark::State& state) {
  const auto p = vehicle();
  for (auto _ : state) benchmark::DoNotOptimize(dl::twin::gear_modes(p, 3).ti.damped_freq_hz);
}

}  // namespace

BENCHMARK(BM_twin_2wd)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_twin_2wd_observed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_twin_4wd_observed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_twin_recording)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_twin_modes_one_gear)->Unit(benchmark::kMillisecond);

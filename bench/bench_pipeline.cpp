// bench_pipeline.cpp — the analysis pipeline (decode -> grid -> detector -> estimators -> ROM,
// VDV) over a 10-minute twin recording on one core.
//
// The recording is the bundled 3rd-gear road scenario (config/scenarios/road_g3_56.yaml, Table 2
// procedure) driven for 600 s, made once in-process with the twin recorder. Counters, per second
// of CPU time: frames, grid rows (`rows`, one per 2 ms) and decoded channel values (`values`);
// `hour_s` is the CPU time one hour of such a recording takes (target: < 10 s). bm_analyze_log
// includes reading the candump -l text, as `driveline analyze` does.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "can/candump.hpp"
#include "can/codec.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

namespace {

constexpr double recording_s = 600.0;

struct Fixture {
  dl::pipeline::AnalyzerConfig config;
  std::vector<dl::can::CanFrame> frames;
  std::string log_path;
  std::uint64_t values = 0;  // decoded channel values in one pass
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    const std::string src = DRIVELINE_SOURCE_DIR;
    x.config = dl::pipeline::load_analyzer_config(src + "/config/analyzer.yaml");
    const auto vehicle = dl::twin::load_vehicle_yaml(src + "/config/vehicle.yaml");
    dl::twin::ScenarioRun run = dl::twin::load_scenario(src + "/config/scenarios/road_g3_56.yaml", vehicle);
    run.scenario.duration_s = recording_s;
    dl::twin::Recorder rec(run, x.config.dbc);
    rec.run([&](const dl::can::CanFrame& fr) { x.frames.push_back(fr); });
    x.log_path = (std::filesystem::temp_directory_path() / "dl_bench_pipeline.log").string();
    dl::can::CandumpWriter w(x.log_path);
    for (const auto& fr : x.frames) w.write(fr, "can0");
    w.close();
    return x;
  }();
  return f;
}

void report(benchmark::State& state, const dl::pipeline::PipelineDiagnostics& d, std::uint64_t passes) {
  std::uint64_t values = 0;
  for (const auto& c : d.channel) values += c.accepted;
  const double n = static_cast<double>(passes);
  state.counters["frames"] = benchmark::Counter(static_cast<double>(d.frames) * n, benchmark::Counter::kIsRate);
  state.counters["rows"] = benchmark::Counter(static_cast<double>(d.rows) * n, benchmark::Counter::kIsRate);
  state.counters["values"] = benchmark::Counter(static_cast<double>(values) * n, benchmark::Counter::kIsRate);
  // CPU seconds per recorded second, times 3600.
  state.counters["hour_s"] =
      benchmark::Counter(recording_s * n / 3600.0, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["events"] = static_cast<double>(d.detector.events);
}

// One frame in, and whatever it completed drained out, as the daemon's processing thread does.
void feed(dl::pipeline::Pipeline& p, const dl::can::CanFrame& fr, dl::pipeline::EventResult& e,
          dl::pipeline::VdvWindowResult& w) {
  p.push(fr);
  while (p.pop_event(e)) benchmark::DoNotOptimize(e.shuffle.freq_hz);
  while (p.pop_window(w)) benchmark::DoNotOptimize(w.window.twvdv);
}

void bm_pipeline_frames(benchmark::State& state) {
  const Fixture& f = fixture();
  const dl::can::Codec codec(f.config.dbc);
  dl::pipeline::PipelineDiagnostics d;
  std::uint64_t passes = 0;
  for (auto _ : state) {
    dl::pipeline::Pipeline p(codec, f.config.pipeline);
    dl::pipeline::EventResult e;
    dl::pipeline::VdvWindowResult w;
    for (const auto& fr : f.frames) {
      feed(p, fr, e, w);
    }
    p.finish();
    d = p.diagnostics();
    ++passes;
  }
  report(state, d, passes);
}
BENCHMARK(bm_pipeline_frames)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// The reference the pipeline figure is read against, in the same run: only the per-frame decode
// the pipeline starts with (one id lookup and the compiled bound signals), over the same frames.
void bm_pipeline_decode_only(benchmark::State& state) {
  const Fixture& f = fixture();
  const dl::can::Codec codec(f.config.dbc);
  std::vector<dl::can::SignalRef> refs;
  for (const auto& b : f.config.pipeline.channels) {
    if (b) refs.push_back({b->message, b->signal});
  }
  const dl::can::SignalSelection sel(codec, refs);
  std::vector<dl::can::SlotValue> out(sel.max_bound_per_message());
  std::uint64_t passes = 0;
  std::uint64_t values = 0;
  for (auto _ : state) {
    for (const auto& fr : f.frames) {
      const std::int32_t m = codec.find_index(fr.id, fr.is_extended());
      if (m < 0) continue;
      const std::size_t n = sel.decode(m, fr, out);
      values += n;
      if (n > 0) benchmark::DoNotOptimize(out[0].value);
    }
    ++passes;
  }
  const double n = static_cast<double>(passes);
  state.counters["frames"] = benchmark::Counter(static_cast<double>(f.frames.size()) * n, benchmark::Counter::kIsRate);
  state.counters["values"] = benchmark::Counter(static_cast<double>(values), benchmark::Counter::kIsRate);
}
BENCHMARK(bm_pipeline_decode_only)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void bm_analyze_log(benchmark::State& state) {
  const Fixture& f = fixture();
  const dl::can::Codec codec(f.config.dbc);
  dl::pipeline::PipelineDiagnostics d;
  std::uint64_t passes = 0;
  for (auto _ : state) {
    dl::pipeline::Pipeline p(codec, f.config.pipeline);
    dl::can::CandumpReader reader(f.log_path);
    dl::can::CanFrame fr;
    dl::pipeline::EventResult e;
    dl::pipeline::VdvWindowResult w;
    while (reader.next(fr)) {
      feed(p, fr, e, w);
    }
    p.finish();
    d = p.diagnostics();
    ++passes;
  }
  report(state, d, passes);
}
BENCHMARK(bm_analyze_log)->Unit(benchmark::kMillisecond)->MinTime(3.0);

}  // namespace

// pipeline_helpers.hpp — twin recordings made in-process, run through the analysis pipeline.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "can/codec.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/pipeline_config.hpp"
#include "pipeline/pipeline_warnings.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

namespace pipeline_test {

inline const std::string source_dir = DRIVELINE_SOURCE_DIR;

inline const dl::twin::VehicleParams& vehicle() {
  static const dl::twin::VehicleParams p = dl::twin::load_vehicle_yaml(source_dir + "/config/vehicle.yaml");
  return p;
}

inline const dl::pipeline::AnalyzerConfig& analyzer() {
  static const dl::pipeline::AnalyzerConfig c =
      dl::pipeline::load_analyzer_config(source_dir + "/config/analyzer.yaml");
  return c;
}

struct Recording {
  std::vector<dl::can::CanFrame> frames;
  nlohmann::ordered_json truth;
};

// Simulates a scenario given as YAML text (over config/vehicle.yaml).
inline Recording record(const std::string& scenario_yaml) {
  const dl::twin::ScenarioRun run = dl::twin::load_scenario_text(scenario_yaml, "test_scenario.yaml", vehicle());
  dl::twin::Recorder rec(run, analyzer().dbc);
  Recording r;
  rec.run([&](const dl::can::CanFrame& f) { r.frames.push_back(f); });
  r.truth = rec.truth();
  return r;
}

struct Analysis {
  std::vector<dl::pipeline::EventResult> events;
  std::vector<dl::pipeline::VdvWindowResult> windows;
  dl::pipeline::PipelineDiagnostics diagnostics;
  dl::rom::RomSnapshot rom;
  std::int64_t origin_ns = 0;
  [[nodiscard]] double t_s(const dl::pipeline::EventResult& e) const {
    return static_cast<double>(e.event.t_ns - origin_ns) * 1e-9;
  }
};

// Runs the pipeline over frames; `filter` may edit or drop (return false) each frame first.
inline Analysis analyse(const std::vector<dl::can::CanFrame>& frames, const dl::pipeline::PipelineConfig& config,
                        const std::function<bool(dl::can::CanFrame&)>& filter = {}) {
  const dl::can::Codec codec(analyzer().dbc);
  dl::pipeline::Pipeline p(codec, config);
  Analysis a;
  dl::pipeline::EventResult e;
  dl::pipeline::VdvWindowResult w;
  const auto drain = [&] {
    while (p.pop_event(e)) a.events.push_back(e);
    while (p.pop_window(w)) a.windows.push_back(w);
  };
  for (dl::can::CanFrame f : frames) {
    if (filter && !filter(f)) continue;
    p.push(f);
    drain();
  }
  p.finish();
  drain();
  a.diagnostics = p.diagnostics();
  a.rom = p.rom();
  a.origin_ns = p.first_frame_ns();
  return a;
}

inline dl::pipeline::PipelineConfig config_without(std::initializer_list<dl::dsp::Channel> absent) {
  dl::pipeline::PipelineConfig c = analyzer().pipeline;
  for (const auto ch : absent) c.channels[dl::dsp::index(ch)].reset();
  return c;
}

// Matches detected events to truth events of the same type within `window_s`; returns the number
// matched and the largest time error.
struct Match {
  std::size_t matched = 0;
  std::size_t truth = 0;
  std::size_t found = 0;
  double max_error_s = 0.0;
};

inline Match match(const Analysis& a, const nlohmann::ordered_json& truth, double window_s = 0.2) {
  Match m;
  m.truth = truth["events"].size();
  m.found = a.events.size();
  std::vector<bool> used(a.events.size(), false);
  for (const auto& t : truth["events"]) {
    std::size_t best = a.events.size();
    double best_d = window_s;
    for (std::size_t i = 0; i < a.events.size(); ++i) {
      if (used[i] || dl::detect::to_string(a.events[i].event.type) != t["type"].get<std::string>()) continue;
      const double d = std::abs(a.t_s(a.events[i]) - t["t_s"].get<double>());
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    if (best < a.events.size()) {
      used[best] = true;
      ++m.matched;
      m.max_error_s = std::max(m.max_error_s, best_d);
    }
  }
  return m;
}

// A run as the warnings channel sees it: every notice drained after each push, the run's
// warnings after finish(); `edit` may change each frame first.
struct Warned {
  std::vector<dl::pipeline::FrameNotice> notices;
  std::vector<dl::pipeline::Warning> warnings;
};

template <class Edit>
Warned warned(const std::vector<dl::can::CanFrame>& frames, const dl::pipeline::PipelineConfig& config, Edit edit) {
  const dl::can::Codec codec(analyzer().dbc);
  dl::pipeline::Pipeline p(codec, config);
  Warned out;
  dl::pipeline::FrameNotice n;
  dl::pipeline::EventResult e;
  dl::pipeline::VdvWindowResult w;
  for (dl::can::CanFrame f : frames) {
    if (!edit(f)) continue;
    p.push(f);
    while (p.pop_notice(n)) out.notices.push_back(n);
    while (p.pop_event(e) || p.pop_window(w)) {
    }
  }
  p.finish();
  while (p.pop_notice(n)) out.notices.push_back(n);
  out.warnings = dl::pipeline::run_warnings(p);
  return out;
}

}  // namespace pipeline_test

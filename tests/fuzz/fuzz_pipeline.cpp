// fuzz_pipeline.cpp — libFuzzer target for what the daemon eats: arbitrary frames with arbitrary
// timestamps into Pipeline::push, configured as config/analyzer.yaml says.
// Properties beyond "no crash, no sanitizer report": run it with -timeout (tools/fuzz.sh does),
// so an input whose work per frame is unbounded (a timestamp jump that fills millions of grid
// rows) is a finding, not a wait; every frame is accounted for in the diagnostics; the ROM holds
// only finite values.
//
// Input: records of 16 bytes: [0] id selector (below 0xF0: one of the DBC's bound ids, else the
// raw id from [1..4]), [1..4] raw id / flags, [5] length, [6..13] payload, [14] timestamp mode
// (0-191: a small step of [15] ms, 192-223: a step of [15] seconds back, 224-254: a jump to a
// timestamp made of payload bytes, 255: the same time again).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "can/codec.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/pipeline_config.hpp"

namespace {

struct Setup {
  dl::pipeline::AnalyzerConfig config;
  std::unique_ptr<dl::can::Codec> codec;
  std::vector<std::pair<std::uint32_t, bool>> ids;
};

const Setup& setup() {
  static const Setup s = [] {
    Setup x;
    x.config = dl::pipeline::load_analyzer_config(std::string(DRIVELINE_SOURCE_DIR) + "/config/analyzer.yaml");
    x.codec = std::make_unique<dl::can::Codec>(x.config.dbc);
    for (const auto& m : x.codec->messages()) x.ids.emplace_back(m.id(), m.extended());
    return x;
  }();
  return s;
}

std::int64_t next_time(std::int64_t t, const std::uint8_t* r) {
  const std::uint8_t mode = r[14];
  if (mode < 192) return t + std::int64_t{r[15]} * 1'000'000;
  if (mode < 224) return t - std::int64_t{r[15]} * 1'000'000'000;
  if (mode < 255) {
    std::int64_t v = 0;
    std::memcpy(&v, r + 6, sizeof v);
    return v;
  }
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Setup& s = setup();
  dl::pipeline::Pipeline p(*s.codec, s.config.pipeline);
  std::int64_t t = 1'700'000'000'000'000'000;
  std::uint64_t pushed = 0;
  for (std::size_t at = 0; at + 16 <= size; at += 16) {
    const std::uint8_t* r = data + at;
    dl::can::CanFrame f;
    std::uint32_t raw = 0;
    std::memcpy(&raw, r + 1, sizeof raw);
    if (r[0] < 0xF0 && !s.ids.empty()) {
      const auto& id = s.ids[r[0] % s.ids.size()];
      f.id = id.first;
      f.flags = id.second ? dl::can::flag_extended : 0;
    } else {
      f.id = raw & 0x1FFFFFFF;
      f.flags = static_cast<std::uint8_t>(raw >> 29);
    }
    f.len = static_cast<std::uint8_t>(r[5] % 9);
    std::memcpy(f.data.data(), r + 6, 8);
    t = next_time(t, r);
    f.timestamp_ns = t;
    p.push(f);
    ++pushed;
    dl::pipeline::EventResult e;
    while (p.pop_event(e)) {
    }
    dl::pipeline::VdvWindowResult w;
    while (p.pop_window(w)) {
    }
  }
  p.finish();
  if (p.diagnostics().frames != pushed) std::abort();
  // What the daemon would publish: a valid ROM entry is finite.
  for (const dl::rom::GearParams& g : p.rom().gear) {
    for (const dl::rom::ShuffleParams* sh : {&g.ti, &g.to}) {
      if (sh->valid && !(std::isfinite(sh->freq_hz) && std::isfinite(sh->zeta))) std::abort();
    }
    if (g.lash.valid && !std::isfinite(g.lash.lash_deg)) std::abort();
  }
  return 0;
}

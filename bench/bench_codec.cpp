// bench_codec.cpp — DBC decode throughput on toyota_2017_ref_pt.dbc (143 messages, all Motorola).
// Target (issue 2): decode all signals of random frames to physical values at >= 100 million
// signals/s on one core (dbcppp: 53 M/s; a hand-written per-message decoder: 185 M/s).
#include <benchmark/benchmark.h>

#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "can/codec.hpp"
#include "can/dbc.hpp"

namespace {

using namespace dl::can;

const Database& toyota() {
  static const Database db = [] {
    DbcParseResult r = parse_dbc_file(std::string(DRIVELINE_SHARED_DIR) + "/dbc-corpus/opendbc/toyota_2017_ref_pt.dbc");
    if (!r.ok()) throw std::runtime_error("toyota_2017_ref_pt.dbc does not parse");
    return std::move(*r.database);
  }();
  return db;
}

struct Workload {
  std::vector<CanFrame> frames;
  std::vector<std::uint32_t> message;  // index into Codec::messages() per frame
};

// Random payloads for messages drawn uniformly; `findable` keeps only ids a bus can carry.
Workload make_frames(const Codec& codec, std::size_t count, bool findable) {
  std::vector<std::uint32_t> candidates;
  for (std::uint32_t i = 0; i < codec.messages().size(); ++i) {
    const MessageCodec& m = codec.messages()[i];
    if (!findable || codec.find(m.id(), m.extended()) == &m) candidates.push_back(i);
  }
  std::mt19937_64 rng(2017);
  Workload w;
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint32_t i = candidates[rng() % candidates.size()];
    CanFrame f;
    codec.messages()[i].init_frame(f);
    for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    w.frames.push_back(f);
    w.message.push_back(i);
  }
  return w;
}

void report(benchmark::State& state, std::size_t signals, std::size_t frames) {
  state.counters["signals/s"] = benchmark::Counter(static_cast<double>(signals), benchmark::Counter::kIsRate);
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

// All signals of each frame to physical values (plus raw and status), decoder known per frame.
void bm_decode_toyota(benchmark::State& state) {
  const Codec codec(toyota());
  const Workload w = make_frames(codec, 4096, false);
  std::vector<SignalValue> out(codec.max_signal_count());
  std::size_t signals = 0;
  std::size_t frames = 0;
  for (auto _ : state) {
    for (std::size_t k = 0; k < w.frames.size(); ++k) {
      const MessageCodec& m = codec.messages()[w.message[k]];
      m.decode(w.frames[k], out);
      benchmark::DoNotOptimize(out.data());
      signals += m.signal_count();
    }
    frames += w.frames.size();
    benchmark::ClobberMemory();
  }
  report(state, signals, frames);
}
BENCHMARK(bm_decode_toyota);

// The same with the frame-id lookup the daemon does per frame.
void bm_lookup_decode_toyota(benchmark::State& state) {
  const Codec codec(toyota());
  const Workload w = make_frames(codec, 4096, true);
  std::vector<SignalValue> out(codec.max_signal_count());
  std::size_t signals = 0;
  std::size_t frames = 0;
  for (auto _ : state) {
    for (const CanFrame& f : w.frames) {
      const MessageCodec* m = codec.find(f);
      m->decode(f, out);
      benchmark::DoNotOptimize(out.data());
      signals += m->signal_count();
    }
    frames += w.frames.size();
    benchmark::ClobberMemory();
  }
  report(state, signals, frames);
}
BENCHMARK(bm_lookup_decode_toyota);

// The daemon's path: a handful of bound signals, every frame of the bus offered to it.
void bm_selection_toyota(benchmark::State& state) {
  const Codec codec(toyota());
  const Workload w = make_frames(codec, 4096, true);
  std::vector<SignalRef> refs;
  for (const auto& m : codec.messages()) {
    if (m.signal_count() == 0 || codec.find(m.id(), m.extended()) != &m) continue;
    refs.push_back({m.name(), m.signal_name(0)});
    if (refs.size() == 8) break;
  }
  const SignalSelection sel(codec, refs);
  std::vector<double> values(sel.size());
  std::size_t written = 0;
  std::size_t frames = 0;
  for (auto _ : state) {
    for (const CanFrame& f : w.frames) written += sel.decode(f, values);
    benchmark::DoNotOptimize(values.data());
    frames += w.frames.size();
  }
  report(state, written, frames);
}
BENCHMARK(bm_selection_toyota);

// Encoding all signals of a message from physical values (the twin's path).
void bm_encode_toyota(benchmark::State& state) {
  const Codec codec(toyota());
  const Workload w = make_frames(codec, 1024, false);
  std::vector<std::vector<double>> values;
  std::vector<SignalValue> out(codec.max_signal_count());
  for (std::size_t k = 0; k < w.frames.size(); ++k) {
    const MessageCodec& m = codec.messages()[w.message[k]];
    m.decode(w.frames[k], out);
    std::vector<double> v(m.signal_count());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = out[i].value;
    values.push_back(std::move(v));
  }
  std::size_t signals = 0;
  std::size_t frames = 0;
  CanFrame f;
  for (auto _ : state) {
    for (std::size_t k = 0; k < w.frames.size(); ++k) {
      const MessageCodec& m = codec.messages()[w.message[k]];
      benchmark::DoNotOptimize(m.encode(values[k], f));
      signals += m.signal_count();
    }
    frames += w.frames.size();
    benchmark::ClobberMemory();
  }
  report(state, signals, frames);
}
BENCHMARK(bm_encode_toyota);

}  // namespace

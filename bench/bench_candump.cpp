// bench_candump.cpp — candump -l parsing throughput, from a file as the daemon's replay reads it.
// Target (issue 2): >= 2 million lines/s.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "can/candump.hpp"

namespace {

// A log of realistic mixed traffic: 11-bit and 29-bit ids, 0..8 bytes, some FD frames.
std::string make_log(std::size_t lines) {
  const std::string path = (std::filesystem::temp_directory_path() / "bench_candump.log").string();
  dl::can::CandumpWriter writer(path);
  std::mt19937_64 rng(42);
  dl::can::CanFrame f;
  std::int64_t t_ns = 1'700'000'000'000'000'000;
  for (std::size_t i = 0; i < lines; ++i) {
    f = dl::can::CanFrame{};
    t_ns += 250'000;
    f.timestamp_ns = t_ns;
    const auto r = rng();
    if (r % 10 == 0) {
      f.flags = dl::can::flag_extended;
      f.id = static_cast<std::uint32_t>(r >> 8) & dl::can::max_extended_id;
    } else {
      f.id = static_cast<std::uint32_t>(r >> 8) & dl::can::max_standard_id;
    }
    f.len = static_cast<std::uint8_t>(r % 20 == 1 ? 8 : (r >> 40) % 9);
    for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    writer.write(f, "can0");
  }
  writer.close();
  return path;
}

void bm_candump_read(benchmark::State& state) {
  static const std::string path = make_log(1'000'000);
  std::uint64_t lines = 0;
  for (auto _ : state) {
    dl::can::CandumpReader reader(path);
    dl::can::CanFrame f;
    while (reader.next(f)) benchmark::DoNotOptimize(f.data[0]);
    lines += reader.line_number();
    if (reader.error_count() != 0) state.SkipWithError("malformed lines in the generated log");
  }
  state.counters["lines_per_s"] = benchmark::Counter(static_cast<double>(lines), benchmark::Counter::kIsRate);
}
BENCHMARK(bm_candump_read)->Unit(benchmark::kMillisecond);

void bm_candump_format(benchmark::State& state) {
  dl::can::CanFrame f;
  f.timestamp_ns = 1'700'000'000'123'456'000;
  f.id = 0x123;
  f.len = 8;
  char buf[dl::can::max_candump_line];
  for (auto _ : state) {
    benchmark::DoNotOptimize(dl::can::format_candump_line(f, "can0", buf));
    ++f.data[0];
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_candump_format);

}  // namespace

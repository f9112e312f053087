// bench_dsp.cpp — streaming DSP throughput in samples/s, one sample at a time as the pipeline calls
// it. Context (issue 4): an hour of a dozen channels at 500 Hz is 21.6 million samples per channel
// stage, to be analysed in < 10 s, so every per-sample stage needs well over 10^7 samples/s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "dsp/channels.hpp"
#include "dsp/iir_design.hpp"
#include "dsp/iso2631.hpp"
#include "dsp/sos.hpp"
#include "dsp/vdv.hpp"

namespace {

using namespace dl::dsp;

std::vector<double> noise(std::size_t n) {
  std::mt19937 rng(5);
  std::normal_distribution<double> d(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = d(rng);
  return x;
}

void run_filter(benchmark::State& state, SosFilter& f) {
  const std::vector<double> x = noise(4096);
  for (auto _ : state) {
    double acc = 0.0;
    for (double v : x) acc += f.process(v);
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(x.size()));
  state.counters["sections"] = static_cast<double>(f.coefficients().count);
}

void bm_sos_butterworth4(benchmark::State& state) {
  SosFilter f;
  if (configure_filter(f, {FilterFamily::butterworth, FilterBand::lowpass, 4, 500.0, 20.0, 0.0, 0.0}) !=
      DesignError::none) {
    state.SkipWithError("design failed");
    return;
  }
  run_filter(state, f);
}
BENCHMARK(bm_sos_butterworth4);

void bm_sos_chebyshev2_bandpass4(benchmark::State& state) {
  SosFilter f;
  if (configure_filter(f, {FilterFamily::chebyshev2, FilterBand::bandpass, 4, 500.0, 2.0, 10.0, 40.0}) !=
      DesignError::none) {
    state.SkipWithError("design failed");
    return;
  }
  run_filter(state, f);
}
BENCHMARK(bm_sos_chebyshev2_bandpass4);

void bm_wk_weighting(benchmark::State& state) {
  SosFilter f;
  if (!configure_weighting(f, IsoWeighting::wk, 500.0)) {
    state.SkipWithError("design failed");
    return;
  }
  run_filter(state, f);
}
BENCHMARK(bm_wk_weighting);

void bm_twvdv_meter(benchmark::State& state) {
  TwvdvMeter m;
  if (!m.configure(TwvdvConfig{})) {
    state.SkipWithError("configure failed");
    return;
  }
  const std::vector<double> a = noise(4096);
  for (auto _ : state) {
    std::size_t windows = 0;
    for (std::size_t i = 0; i < a.size(); ++i) windows += m.process(a[i], 100.0 * a[a.size() - 1 - i]) ? 1U : 0U;
    benchmark::DoNotOptimize(windows);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.size()));
}
BENCHMARK(bm_twvdv_meter);

// Three channels at 100 Hz, 50 Hz and 500 Hz onto the 500 Hz grid; items = grid rows.
void bm_channel_bank(benchmark::State& state) {
  ChannelBankConfig c = default_channel_bank_config();
  for (auto& p : c.present) p = false;
  for (Channel ch : {Channel::tiss_rpm, Channel::prop_torque_nm, Channel::seat_accel_x_g}) c.present[index(ch)] = true;
  c.channel[index(Channel::tiss_rpm)].nominal_cycle_s = 0.010;
  c.channel[index(Channel::prop_torque_nm)].nominal_cycle_s = 0.020;
  c.channel[index(Channel::seat_accel_x_g)].nominal_cycle_s = 0.002;
  ChannelBank bank;
  if (!bank.configure(c)) {
    state.SkipWithError("configure failed");
    return;
  }
  constexpr std::int64_t ms = 1'000'000;
  std::int64_t t = 1'700'000'000'000'000'000;
  GridRow row;
  std::int64_t rows = 0;
  for (auto _ : state) {
    for (int i = 0; i < 1000; ++i) {
      t += 2 * ms;
      if (t % (10 * ms) == 0) bank.push(Channel::tiss_rpm, t, 1000.0 + static_cast<double>(i));
      if (t % (20 * ms) == 0) bank.push(Channel::prop_torque_nm, t, 50.0);
      bank.push(Channel::seat_accel_x_g, t, 0.01);
      while (bank.next_row(row)) ++rows;
    }
    benchmark::DoNotOptimize(row);
  }
  state.SetItemsProcessed(rows);
}
BENCHMARK(bm_channel_bank);

}  // namespace

// test_resample.cpp — per-channel resampling onto the grid, staleness and loss counters, and the
// multi-channel release rule.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "dsp/channels.hpp"
#include "dsp/resample.hpp"

using namespace dl::dsp;

namespace {

constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t t0 = 1'700'000'000'000'000'000;  // an epoch time, as in real logs

ResamplerConfig cfg(double cycle_s, double stale = 3.0, Interpolation in = Interpolation::linear) {
  ResamplerConfig c;
  c.nominal_cycle_s = cycle_s;
  c.stale_cycles = stale;
  c.interpolation = in;
  return c;
}

}  // namespace

TEST_CASE("linear interpolation between irregular samples is exact for a ramp") {
  ChannelResampler r;
  r.configure(cfg(0.010));
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::int64_t> jitter(-2 * ms, 2 * ms);
  std::int64_t t = t0;
  for (int i = 0; i < 200; ++i) {
    r.push(t, 3.0 + 0.5 * static_cast<double>(t - t0) * 1e-9);
    t += 10 * ms + jitter(rng);
  }
  const std::int64_t newest = r.newest_ns();
  for (std::int64_t g = newest - 900 * ms; g <= newest; g += 2 * ms) {
    const ResampledValue v = r.at(g);
    REQUIRE(v.status == SampleStatus::ok);
    REQUIRE(v.value == Approx(3.0 + 0.5 * static_cast<double>(g - t0) * 1e-9).epsilon(1e-12));
  }
  CHECK(r.counters().accepted == 200);
  CHECK(r.counters().gaps == 0);
}

TEST_CASE("a sine sampled at 100 Hz is reconstructed within the linear-interpolation bound") {
  ChannelResampler r;
  r.configure(cfg(0.010));
  const double f = 2.0;
  for (int i = 0; i < 300; ++i) {
    const std::int64_t t = t0 + i * 10 * ms;
    r.push(t, std::sin(2.0 * std::numbers::pi * f * i * 0.010));
  }
  // Error bound of linear interpolation: h^2/8 max|x''| = (0.01^2 / 8) (2 pi f)^2.
  const double bound = 0.01 * 0.01 / 8.0 * std::pow(2.0 * std::numbers::pi * f, 2.0);
  for (std::int64_t g = t0 + 2000 * ms; g < t0 + 2990 * ms; g += 2 * ms) {
    const double t_s = static_cast<double>(g - t0) * 1e-9;
    const ResampledValue v = r.at(g);
    REQUIRE(v.valid());
    REQUIRE(std::abs(v.value - std::sin(2.0 * std::numbers::pi * f * t_s)) <= bound * 1.0001);
  }
}

TEST_CASE("duplicates, time going backwards, non-finite values and gaps are counted") {
  ChannelResampler r;
  r.configure(cfg(0.010));
  r.push(t0, 1.0);
  r.push(t0 + 10 * ms, 2.0);
  r.push(t0 + 10 * ms, 99.0);  // duplicate: first wins
  r.push(t0 + 5 * ms, 99.0);   // backwards
  r.push(t0 + 20 * ms, std::numeric_limits<double>::quiet_NaN());
  r.push(t0 + 30 * ms, 3.0);  // 20 ms after the last accepted: > 1.5 cycles -> gap
  r.push(t0 + 80 * ms, 4.0);  // gap
  const ResamplerCounters& c = r.counters();
  CHECK(c.accepted == 4);
  CHECK(c.duplicates == 1);
  CHECK(c.backwards == 1);
  CHECK(c.nonfinite == 1);
  CHECK(c.gaps == 2);
  CHECK(r.at(t0 + 10 * ms).value == 2.0);
  CHECK(r.at(t0 + 20 * ms).value == Approx(2.5));
}

TEST_CASE("values older than N cycles are invalid and counted, recent ones are held") {
  ChannelResampler r;
  r.configure(cfg(0.010, 3.0));
  for (int i = 0; i <= 10; ++i) r.push(t0 + i * 10 * ms, static_cast<double>(i));
  const std::int64_t last = t0 + 100 * ms;
  CHECK(r.at(last + 15 * ms).status == SampleStatus::held);
  CHECK(r.at(last + 15 * ms).value == 10.0);
  CHECK(r.at(last + 30 * ms).status == SampleStatus::held);
  const ResampledValue stale = r.at(last + 31 * ms);
  CHECK(stale.status == SampleStatus::stale);
  CHECK_FALSE(stale.valid());
  CHECK(r.counters().stale_outputs == 1);
  // Inside a long gap between two samples, the value is stale once the sample before is too old.
  r.push(last + 200 * ms, 20.0);
  CHECK(r.at(last + 20 * ms).status == SampleStatus::ok);
  CHECK(r.at(last + 100 * ms).status == SampleStatus::stale);
  CHECK(r.counters().stale_outputs == 2);
  CHECK(r.at(t0 - 1 * ms).status == SampleStatus::too_old);
  CHECK(r.counters().history_misses == 1);
}

TEST_CASE("the cycle is learned as the median of the first intervals") {
  ChannelResampler r;
  r.configure(cfg(0.0));
  r.push(t0, 0.0);
  CHECK(r.at(t0 + 5 * ms).status == SampleStatus::no_data);  // cycle unknown: no guessing
  CHECK(r.at(t0).status == SampleStatus::ok);
  std::int64_t t = t0;
  for (int i = 0; i < 8; ++i) {
    t += (i == 3 ? 40 : 20) * ms;  // one lost frame among the first intervals
    r.push(t, static_cast<double>(i));
  }
  CHECK(r.cycle_s() == Approx(0.020));
  CHECK(r.stale_limit_ns() == 60 * ms);
  r.push(t + 60 * ms, 1.0);
  CHECK(r.counters().gaps == 1);
}

TEST_CASE("discrete channels hold the previous value") {
  ChannelResampler r;
  r.configure(cfg(0.100, 3.0, Interpolation::hold));
  r.push(t0, 3.0);
  r.push(t0 + 100 * ms, 4.0);
  CHECK(r.at(t0 + 99 * ms).value == 3.0);
  CHECK(r.at(t0 + 100 * ms).value == 4.0);
}

TEST_CASE("the grid sits on absolute multiples of the period") {
  AnalysisGrid g;
  REQUIRE(g.configure(500.0));
  CHECK(g.peek(t0 + 1) == t0 + 2 * ms);
  g.advance();
  CHECK(g.peek(0) == t0 + 4 * ms);
  CHECK_FALSE(g.configure(0.0));
  CHECK_FALSE(g.configure(-1.0));
  AnalysisGrid odd;
  REQUIRE(odd.configure(300.0));  // 3.333... ms: ticks do not drift
  const std::int64_t first = odd.peek(t0);
  for (int i = 0; i < 3000; ++i) odd.advance();
  CHECK(odd.peek(0) - first == 10'000 * ms);
}

TEST_CASE("the channel bank releases rows in order once every present channel can be interpolated") {
  ChannelBankConfig cfg_bank = default_channel_bank_config();
  for (auto& p : cfg_bank.present) p = false;
  cfg_bank.present[index(Channel::tiss_rpm)] = true;
  cfg_bank.present[index(Channel::gear)] = true;
  cfg_bank.present[index(Channel::seat_accel_x_g)] = true;
  cfg_bank.channel[index(Channel::tiss_rpm)].nominal_cycle_s = 0.010;
  cfg_bank.channel[index(Channel::gear)].nominal_cycle_s = 0.100;
  cfg_bank.channel[index(Channel::seat_accel_x_g)].nominal_cycle_s = 0.002;
  cfg_bank.max_latency_s = 0.25;
  ChannelBank bank;
  REQUIRE(bank.configure(cfg_bank));

  GridRow row;
  std::int64_t last_t = 0;
  std::uint64_t rows = 0;
  const auto drain = [&] {
    while (bank.next_row(row)) {
      REQUIRE(row.t_ns > last_t);
      if (last_t != 0) REQUIRE(row.t_ns - last_t == 2 * ms);
      last_t = row.t_ns;
      ++rows;
      REQUIRE(row.valid(Channel::tiss_rpm));
      REQUIRE(row.valid(Channel::gear));
      REQUIRE(row.valid(Channel::seat_accel_x_g));
      REQUIRE_FALSE(row.valid(Channel::pedal_pct));  // absent: never valid, never blocks
      const double t_s = static_cast<double>(row.t_ns - t0) * 1e-9;
      REQUIRE(row[Channel::tiss_rpm] == Approx(1000.0 + 100.0 * t_s).epsilon(1e-12));
      REQUIRE(row[Channel::gear] == static_cast<double>((row.t_ns - t0) / (1000 * ms)));
    }
  };
  for (std::int64_t t = t0; t <= t0 + 3000 * ms; t += 2 * ms) {
    const double t_s = static_cast<double>(t - t0) * 1e-9;
    if ((t - t0) % (10 * ms) == 0) bank.push(Channel::tiss_rpm, t, 1000.0 + 100.0 * t_s);
    if ((t - t0) % (100 * ms) == 0) bank.push(Channel::gear, t, static_cast<double>((t - t0) / (1000 * ms)));
    bank.push(Channel::seat_accel_x_g, t, 0.01);
    bank.push(Channel::pedal_pct, t, 5.0);  // not present: ignored and counted
    drain();
  }
  // Rows wait for the 100 ms gear channel: everything up to its newest sample is out.
  CHECK(last_t == t0 + 3000 * ms);
  CHECK(rows == 1501);
  CHECK(bank.ignored() == 1501);
  CHECK(bank.counters(Channel::tiss_rpm).stale_outputs == 0);
}

TEST_CASE("a silent channel does not hold rows back beyond the latency and reads stale") {
  ChannelBankConfig c = default_channel_bank_config();
  for (auto& p : c.present) p = false;
  c.present[index(Channel::tiss_rpm)] = true;
  c.present[index(Channel::toss_rpm)] = true;
  c.channel[index(Channel::tiss_rpm)].nominal_cycle_s = 0.010;
  c.channel[index(Channel::toss_rpm)].nominal_cycle_s = 0.010;
  c.max_latency_s = 0.1;
  ChannelBank bank;
  REQUIRE(bank.configure(c));
  GridRow row;
  int stale_rows = 0, rows = 0;
  for (std::int64_t t = t0; t <= t0 + 1000 * ms; t += 10 * ms) {
    bank.push(Channel::tiss_rpm, t, 1.0);
    if (t < t0 + 300 * ms) bank.push(Channel::toss_rpm, t, 2.0);  // then it goes silent
    while (bank.next_row(row)) {
      ++rows;
      REQUIRE(row.valid(Channel::tiss_rpm));
      if (!row.valid(Channel::toss_rpm)) {
        ++stale_rows;
        REQUIRE(row.status[index(Channel::toss_rpm)] == SampleStatus::stale);
        REQUIRE(row[Channel::toss_rpm] == 0.0);  // invalid values are zeroed, never garbage
      }
    }
  }
  // Rows stop 100 ms behind the newest input; toss is held for 3 cycles (30 ms) then stale.
  CHECK(row.t_ns == t0 + 900 * ms);
  CHECK(rows == 451);
  CHECK(stale_rows == (900 - 290 - 30) / 2);
  CHECK(bank.counters(Channel::toss_rpm).stale_outputs == static_cast<std::uint64_t>(stale_rows));
}

TEST_CASE("channel names round-trip") {
  for (std::size_t i = 0; i < channel_count; ++i) {
    const auto c = static_cast<Channel>(i);
    CHECK(channel_from_name(channel_name(c)) == c);
  }
  CHECK_FALSE(channel_from_name("no_such_channel").has_value());
  CHECK(channel_is_discrete(Channel::gear));
  CHECK_FALSE(channel_is_discrete(Channel::tiss_rpm));
  ChannelBank bank;
  ChannelBankConfig bad = default_channel_bank_config();
  bad.grid_rate_hz = 0.0;
  CHECK_FALSE(bank.configure(bad));
}

// The time model of the frame stream (issue 12): a glitched timestamp is dropped and counted, a
// discontinuity starts a new segment with no filler rows, and the work per frame (grid rows per
// frame) stays bounded whatever the timestamps are.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <random>

#include "pipeline/frame_clock.hpp"
#include "pipeline_helpers.hpp"

using namespace pipeline_test;
using dl::pipeline::ClockStep;
using dl::pipeline::FrameClock;

namespace {

constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t s = 1'000'000'000;

const Recording& run() {
  static const Recording r = record(R"(name: g3
duration_s: 30
gear: 3
seed: 11
procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}
)");
  return r;
}

const Analysis& clean() {
  static const Analysis a = analyse(run().frames, analyzer().pipeline);
  return a;
}

std::size_t middle_index() { return run().frames.size() / 2; }

}  // namespace

TEST_CASE("FrameClock: in line, glitch, jump, and a glitch replaced by another out-of-line frame") {
  FrameClock c;
  REQUIRE(c.configure({2.0, 0.5}));
  CHECK(c.step(100 * s) == ClockStep::accept);
  CHECK(c.step(100 * s + 10 * ms) == ClockStep::accept);
  CHECK(c.step(100 * s - 400 * ms) == ClockStep::accept);             // late, within the backward limit
  CHECK(c.step(3700 * s) == ClockStep::hold);                         // an hour ahead ...
  CHECK(c.step(100 * s + 20 * ms) == ClockStep::glitch_then_accept);  // ... alone: a glitch
  CHECK(c.step(50 * s) == ClockStep::hold);                           // 50 s back ...
  CHECK(c.step(9 * s) == ClockStep::glitch_then_hold);                // ... and another, unrelated
  CHECK(c.step(9 * s + 5 * ms) == ClockStep::jump);                   // this one follows it: a jump
  CHECK(c.reference_ns() == 100 * s + 20 * ms);                       // from the newest time before it
  CHECK(c.newest_ns() == 9 * s + 5 * ms);
  CHECK(c.step(9 * s + 6 * ms) == ClockStep::accept);
  CHECK(c.step(200 * s) == ClockStep::hold);
  CHECK(c.drop_held());
  CHECK_FALSE(c.drop_held());
  CHECK_FALSE(c.configure({0.0, 0.5}));
  CHECK_FALSE(c.configure({std::numeric_limits<double>::infinity(), 0.5}));
}

TEST_CASE("FrameClock: the extremes of int64 never overflow the comparison") {
  FrameClock c;
  REQUIRE(c.configure({2.0, 0.5}));
  const std::int64_t lo = std::numeric_limits<std::int64_t>::min();
  const std::int64_t hi = std::numeric_limits<std::int64_t>::max();
  CHECK(c.step(lo) == ClockStep::accept);
  CHECK(c.step(hi) == ClockStep::hold);
  CHECK(c.step(lo + 1) == ClockStep::glitch_then_accept);
  CHECK(c.step(hi) == ClockStep::hold);
  CHECK(c.step(hi - 1) == ClockStep::jump);
}

TEST_CASE("one frame stamped an hour ahead mid-log: dropped as a glitch, nothing else changes") {
  std::vector<dl::can::CanFrame> frames = run().frames;
  frames[middle_index()].timestamp_ns += 3600 * s;
  const Analysis a = analyse(frames, analyzer().pipeline);
  CHECK(a.diagnostics.time_glitches == 1);
  CHECK(a.diagnostics.time_jumps == 0);
  CHECK(a.diagnostics.rows <= clean().diagnostics.rows + 1);  // no grid filled up to the glitch
  CHECK(a.diagnostics.frames == frames.size());
  const Match m = match(a, run().truth);
  CHECK(m.matched == m.truth);
  CHECK(m.found == m.truth);
}

TEST_CASE("a 30-day gap mid-log: a new segment, no filler rows, every event on both sides") {
  std::vector<dl::can::CanFrame> frames = run().frames;
  // Cut between two events (the run's truth events are a few seconds apart), 30 days later.
  const std::int64_t t0 = frames.front().timestamp_ns;
  const std::int64_t cut = t0 + 14 * s;
  for (auto& f : frames) {
    if (f.timestamp_ns >= cut) f.timestamp_ns += 30LL * 24 * 3600 * s;
  }
  const Analysis a = analyse(frames, analyzer().pipeline);
  CHECK(a.diagnostics.time_jumps == 1);
  CHECK(a.diagnostics.time_glitches == 0);
  CHECK(a.diagnostics.rows <= clean().diagnostics.rows + 200);  // a fresh grid start, not 1.3e9 rows
  // Events after the cut are 30 days later than their truth; shift them back to compare.
  Analysis shifted = a;
  for (auto& e : shifted.events) {
    if (e.event.t_ns >= cut) e.event.t_ns -= 30LL * 24 * 3600 * s;
  }
  const Match m = match(shifted, run().truth);
  CHECK(m.matched + 1 >= m.truth);  // an event straddling the cut may be cut short and refused
  CHECK(m.found <= m.truth);
}

TEST_CASE("a log whose halves are swapped: one jump back, the events of both halves found") {
  const std::vector<dl::can::CanFrame>& in = run().frames;
  const std::int64_t cut = in.front().timestamp_ns + 14 * s;
  std::vector<dl::can::CanFrame> frames;
  for (const auto& f : in)
    if (f.timestamp_ns >= cut) frames.push_back(f);
  for (const auto& f : in)
    if (f.timestamp_ns < cut) frames.push_back(f);
  const Analysis a = analyse(frames, analyzer().pipeline);
  CHECK(a.diagnostics.time_jumps == 1);
  CHECK(a.diagnostics.time_glitches == 0);
  // Without the time model the second half (older stamps) is dropped frame by frame.
  CHECK(a.diagnostics.time_backwards == 0);
  Analysis relative = a;
  relative.origin_ns = in.front().timestamp_ns;
  const Match m = match(relative, run().truth);
  CHECK(m.matched + 2 >= m.truth);  // the events cut by the two segment ends may be refused
  CHECK(m.matched >= clean().events.size() - 2);
}

TEST_CASE("adversarial timestamps: the grid rows per frame stay bounded, every frame is counted") {
  std::mt19937_64 rng(42);
  const std::vector<dl::can::CanFrame>& in = run().frames;
  const std::size_t n = std::min<std::size_t>(in.size(), 20000);
  const auto limit_rows = [&](const Analysis& a) {
    // At most max_forward_jump_s of grid per accepted frame, and in practice far less.
    return a.diagnostics.rows <= static_cast<std::uint64_t>(n) * 1000U;
  };
  SECTION("random 64-bit stamps") {
    std::vector<dl::can::CanFrame> frames(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n));
    for (auto& f : frames) f.timestamp_ns = static_cast<std::int64_t>(rng());
    const Analysis a = analyse(frames, analyzer().pipeline);
    CHECK(a.diagnostics.frames == n);
    CHECK(a.diagnostics.time_glitches + a.diagnostics.time_jumps > n / 3);
    CHECK(a.diagnostics.rows < n);  // almost nothing is in line with anything
    CHECK(limit_rows(a));
  }
  SECTION("every other frame at 1e18 ns") {
    std::vector<dl::can::CanFrame> frames(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n));
    for (std::size_t i = 1; i < frames.size(); i += 2) frames[i].timestamp_ns = 1'000'000'000'000'000'000;
    const Analysis a = analyse(frames, analyzer().pipeline);
    CHECK(a.diagnostics.frames == n);
    CHECK(a.diagnostics.time_glitches >= n / 2 - 1);
    CHECK(limit_rows(a));
    CHECK(a.diagnostics.rows <= clean().diagnostics.rows);
  }
  SECTION("decreasing stamps, 1 ms apart") {
    std::vector<dl::can::CanFrame> frames(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n));
    for (std::size_t i = 0; i < frames.size(); ++i)
      frames[i].timestamp_ns = 1'700'000'000 * s - static_cast<std::int64_t>(i) * ms;
    const Analysis a = analyse(frames, analyzer().pipeline);
    CHECK(a.diagnostics.frames == n);
    CHECK(a.diagnostics.time_backwards + a.diagnostics.time_glitches + a.diagnostics.time_jumps > n / 2);
    CHECK(limit_rows(a));
  }
  SECTION("the extremes of int64 alternating") {
    std::vector<dl::can::CanFrame> frames(in.begin(), in.begin() + static_cast<std::ptrdiff_t>(n));
    for (std::size_t i = 0; i < frames.size(); ++i)
      frames[i].timestamp_ns =
          i % 2 == 0 ? std::numeric_limits<std::int64_t>::min() : std::numeric_limits<std::int64_t>::max();
    const Analysis a = analyse(frames, analyzer().pipeline);
    CHECK(a.diagnostics.frames == n);
    CHECK(limit_rows(a));
  }
}

TEST_CASE("time.max_forward_jump_s from the analyzer file decides what a gap is") {
  std::vector<dl::can::CanFrame> frames;
  const std::int64_t t0 = run().frames.front().timestamp_ns;
  for (const auto& f : run().frames) {
    const std::int64_t t = f.timestamp_ns - t0;
    if (t < 5 * s + 500 * ms || t > 6 * s + 500 * ms) frames.push_back(f);  // a 1 s silence
  }
  CHECK(analyse(frames, analyzer().pipeline).diagnostics.time_jumps == 0);  // 2 s: an ordinary gap
  const std::string text =
      "dbc: ../dbc/vehicle.dbc\n"
      "vehicle: {gear_ratios: [4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1, 0.854, 0.689, 0.636],"
      " final_drive: 3.55, tire_rolling_radius_m: 0.4}\n"
      "channels:\n"
      "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}\n"
      "  toss_rpm: {message: TCM_ShaftSpeeds, signal: TransOutputSpeed}\n"
      "  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition}\n"
      "  gear: {message: TCM_Status, signal: GearEngaged}\n"
      "time:\n  max_forward_jump_s: 0.5\n";
  const auto cfg = dl::pipeline::load_analyzer_config_text(text, "cfg.yaml", source_dir + "/config");
  CHECK(cfg.pipeline.clock.max_forward_jump_s == 0.5);
  const Analysis a = analyse(frames, cfg.pipeline);
  CHECK(a.diagnostics.time_jumps == 1);
  CHECK_THROWS_WITH(
      dl::pipeline::load_analyzer_config_text(text + "  max_backward_jump_s: 0\n", "cfg.yaml", source_dir + "/config"),
      Catch::Contains("cfg.yaml:10: time.max_backward_jump_s"));
}

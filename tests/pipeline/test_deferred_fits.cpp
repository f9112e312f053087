// Deferred fits (PipelineConfig::deferred_fits): the shuffle and lash fits run on another thread
// and their results are applied in event order, so the events and the ROM are those of the inline
// pipeline; a fit thread that falls behind makes the frame path wait (counted), never loses an
// event; the frame path still allocates nothing.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <thread>

#include "counting_new.hpp"
#include "pipeline/pipeline_json.hpp"
#include "pipeline_helpers.hpp"

namespace {

using dl::pipeline::EventResult;
using dl::pipeline::Pipeline;

const pipeline_test::Recording& recording() {
  static const auto rec = pipeline_test::record(
      "name: a\nduration_s: 40\ngear: 4\nseed: 5\n"
      "procedure: {centre_speed_kph: 73, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}\n");
  return rec;
}

struct Deferred {
  std::vector<EventResult> events;
  dl::pipeline::PipelineDiagnostics diagnostics;
  dl::rom::RomSnapshot rom;
  std::int64_t origin_ns = 0;
  std::size_t allocations = 0;
};

// Runs the frames with a fit thread that sleeps `fit_delay` before each fit.
// The bundled file's settings with the lag estimate on (off by default), so it is compared too.
dl::pipeline::PipelineConfig with_lag() {
  dl::pipeline::PipelineConfig c = pipeline_test::analyzer().pipeline;
  c.alignment.estimate_lag = true;
  return c;
}

Deferred run_deferred(std::size_t slots, std::chrono::milliseconds fit_delay) {
  dl::pipeline::PipelineConfig config = with_lag();
  config.deferred_fits = slots;
  const dl::can::Codec codec(pipeline_test::analyzer().dbc);
  Pipeline p(codec, config);
  std::atomic<bool> stop{false};
  std::thread fitter([&] {
    while (!stop.load()) {
      std::this_thread::sleep_for(fit_delay);
      if (!p.run_deferred_fit()) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  });
  Deferred d;
  d.events.reserve(256);
  EventResult e;
  dl::pipeline::VdvWindowResult w;
  counting_new::arm(true);
  for (const auto& f : recording().frames) {
    p.push(f);
    while (p.pop_event(e)) d.events.push_back(e);
    while (p.pop_window(w)) {
    }
  }
  p.finish();
  while (p.fits_pending()) p.poll();
  while (p.pop_event(e)) d.events.push_back(e);
  counting_new::arm(false);
  d.allocations = counting_new::count();
  stop.store(true);
  fitter.join();
  d.diagnostics = p.diagnostics();
  d.rom = p.rom();
  d.origin_ns = p.first_frame_ns();
  return d;
}

nlohmann::ordered_json events_json(const std::vector<EventResult>& events, std::int64_t origin_ns) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const auto& e : events) j.push_back(dl::pipeline::event_json(e, origin_ns));
  return j;
}

}  // namespace

TEST_CASE("deferred fits give the inline pipeline's events and ROM") {
  const pipeline_test::Analysis inline_run = pipeline_test::analyse(recording().frames, with_lag());
  REQUIRE(inline_run.events.size() >= 6);
  const Deferred d = run_deferred(8, std::chrono::milliseconds(0));
  CHECK(d.diagnostics.fits_deferred == inline_run.events.size());
  CHECK(inline_run.diagnostics.fits_deferred == 0);
  CHECK(events_json(d.events, d.origin_ns).dump() == events_json(inline_run.events, inline_run.origin_ns).dump());
  CHECK(dl::pipeline::rom_json(d.rom).dump() == dl::pipeline::rom_json(inline_run.rom).dump());
  CHECK(d.diagnostics.shuffle_status == inline_run.diagnostics.shuffle_status);
  CHECK(d.diagnostics.lash_status == inline_run.diagnostics.lash_status);
  CHECK(d.diagnostics.lash_skipped == inline_run.diagnostics.lash_skipped);
  // The lag estimate rides with the lash fit and is pooled in event order: the same per event and
  // the same diagnostics.alignment, and it ran at all (tip-ins with a located traverse).
  REQUIRE(d.events.size() == inline_run.events.size());
  std::size_t lags = 0;
  for (std::size_t i = 0; i < d.events.size(); ++i) {
    CHECK(d.events[i].lag_run == inline_run.events[i].lag_run);
    CHECK(d.events[i].lag.lag_s == inline_run.events[i].lag.lag_s);
    if (d.events[i].lag.ok()) ++lags;
  }
  CHECK(lags > 0);
  CHECK(dl::pipeline::diagnostics_json(d.diagnostics)["alignment"].dump() ==
        dl::pipeline::diagnostics_json(inline_run.diagnostics)["alignment"].dump());
  CHECK(d.allocations == 0);
}

TEST_CASE("a fit thread that falls behind makes the frame path wait, counted, and loses no event") {
  const pipeline_test::Analysis inline_run =
      pipeline_test::analyse(recording().frames, pipeline_test::analyzer().pipeline);
  // One slot and a fit thread far slower than the events (each fit 400 ms late): the next event's
  // window finds the slot busy.
  const Deferred d = run_deferred(1, std::chrono::milliseconds(400));
  CHECK(d.diagnostics.fit_waits > 0);
  CHECK(d.events.size() == inline_run.events.size());
  CHECK(dl::pipeline::rom_json(d.rom).dump() == dl::pipeline::rom_json(inline_run.rom).dump());
}

// The pipeline allocates nothing per frame once constructed (STYLE habit 4).
#include <catch2/catch.hpp>

#include "counting_new.hpp"
#include "pipeline_helpers.hpp"

TEST_CASE("the pipeline's push() and finish() allocate nothing after construction") {
  const auto rec = pipeline_test::record(
      "name: a\nduration_s: 20\ngear: 3\nseed: 3\n"
      "procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}\n");
  const dl::can::Codec codec(pipeline_test::analyzer().dbc);
  dl::pipeline::Pipeline p(codec, pipeline_test::analyzer().pipeline);
  dl::pipeline::EventResult e;
  dl::pipeline::VdvWindowResult w;
  std::size_t events = 0;
  counting_new::arm(true);
  for (const auto& f : rec.frames) {
    p.push(f);
    while (p.pop_event(e)) ++events;
    while (p.pop_window(w)) {
    }
  }
  p.finish();
  while (p.pop_event(e)) ++events;
  counting_new::arm(false);
  CHECK(events >= 3);
  CHECK(counting_new::count() == 0);
}

// The detector's process() and finish() allocate nothing (STYLE habit 4): the counting global
// operator new of tests/common, armed only around the calls under test.
#include <catch2/catch.hpp>

#include "detect_helpers.hpp"

#include "counting_new.hpp"

using namespace dl::detect;
using namespace dl::detect::test;

TEST_CASE("process() and finish() allocate nothing over TI, TO and SB events") {
  Scene s;
  s.duration_s = 12.0;
  s.pedal = [](double t) { return pedal_pulse(1.0, 1.3, 50.0)(t) + pedal_pulse(4.0, 7.0)(t); };
  s.tis = [](double t) { return 2000.0 + 30.0 * std::sin(2.0 * std::numbers::pi * 3.4 * t); };
  s.prop_torque = [](double t) { return 300.0 * std::sin(2.0 * std::numbers::pi * 1.1 * t); };
  EventDetector d;
  d.configure(test_config(), all_present());
  std::vector<DetectorRow> rows;
  for (int i = 0; i < 6000; ++i) rows.push_back(row_at(s, i / fs_hz));
  std::size_t events = 0;
  counting_new::arm(true);
  for (const auto& r : rows) events += d.process(r) ? 1U : 0U;
  while (d.finish()) ++events;
  counting_new::arm(false);
  CHECK(events == 3);
  CHECK(counting_new::count() == 0);
}

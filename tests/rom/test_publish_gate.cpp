// test_publish_gate.cpp — each withhold reason, the change step, the refresh period, the
// withdrawal of an item gone implausible, and the rate limit deferring then sending.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "counting_new.hpp"
#include "rom/publish_gate.hpp"
#include "rom_fixture.hpp"

using dl::rom::GateItem;
using dl::rom::ItemKind;
using dl::rom::PublishGate;
using dl::rom::PublishGateConfig;
using dl::rom::PublishItem;
using dl::rom::RomSnapshot;
using dl::rom::Withheld;

namespace {

constexpr std::int64_t s_ns = 1'000'000'000;

// A snapshot with only gear 4's locked TI and gear 4's lash set.
RomSnapshot one_item() {
  RomSnapshot s;
  s.gear[3].ti = rom_fixture::shuffle(4.41, 0.077, 6);
  s.gear[3].lash = rom_fixture::lash(11.6, 30.0, 27.0, 6);
  return s;
}

std::vector<PublishItem> run(PublishGate& gate, const RomSnapshot& s, std::int64_t t_ns) {
  std::array<PublishItem, PublishGate::item_count> buf{};
  const std::size_t n = gate.update(s, t_ns, buf);
  return {buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n)};
}

const GateItem ti4{4, ItemKind::ti, false};
const GateItem lash4{4, ItemKind::lash, false};

}  // namespace

TEST_CASE("publish gate: each withhold reason, with value and limit") {
  PublishGate gate;
  struct Case {
    const char* what;
    void (*mutate)(dl::rom::ShuffleParams&);
    Withheld reason;
    const char* text;
  };
  const std::vector<Case> cases{
      {"no estimate", [](dl::rom::ShuffleParams& p) { p.valid = false; }, Withheld::no_estimate, "no estimate"},
      {"NaN", [](dl::rom::ShuffleParams& p) { p.zeta = std::numeric_limits<double>::quiet_NaN(); },
       Withheld::not_finite, "not finite"},
      {"low freq", [](dl::rom::ShuffleParams& p) { p.freq_hz = 0.6; }, Withheld::freq_out_of_range,
       "freq 0.600 Hz beyond 1 Hz"},
      {"high freq", [](dl::rom::ShuffleParams& p) { p.freq_hz = 16.0; }, Withheld::freq_out_of_range, "beyond 15 Hz"},
      {"zeta", [](dl::rom::ShuffleParams& p) { p.zeta = 1.2; }, Withheld::zeta_out_of_range, "zeta 1.200 beyond 1"},
      {"events", [](dl::rom::ShuffleParams& p) { p.n = 2; }, Withheld::too_few_events, "gear 4 TI withheld: n 2 < 3"},
      {"std", [](dl::rom::ShuffleParams& p) { p.std_hz = 0.4 * p.freq_hz; }, Withheld::std_too_large, "0.400 > 0.3"},
      {"ci95",
       [](dl::rom::ShuffleParams& p) {
         p.freq_ci95_hz = {true, p.freq_hz * 0.8, p.freq_hz * 1.2};
       },
       Withheld::ci95_too_wide, "0.200 > 0.1"},
      {"converged", [](dl::rom::ShuffleParams& p) { p.converged = false; }, Withheld::not_converged, "not converged"},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    RomSnapshot s = one_item();
    c.mutate(s.gear[3].ti);
    gate.configure({});
    const auto sent = run(gate, s, 0);
    CHECK(gate.withheld(ti4).reason == c.reason);
    CHECK_THAT(PublishGate::describe(ti4, gate.withheld(ti4)), Catch::Contains(c.text));
    for (const PublishItem& p : sent) CHECK_FALSE(p.item == ti4);  // withheld, never sent
  }
  RomSnapshot s = one_item();
  s.gear[3].lash.lash_deg = 50.0;
  gate.configure({});
  (void)run(gate, s, 0);
  CHECK(gate.withheld(lash4).reason == Withheld::lash_out_of_range);
  CHECK(gate.withheld(lash4).limit == 45.0);
}

TEST_CASE("publish gate: first send, then only on a step or after the refresh period") {
  PublishGateConfig c;
  c.step_rel = 0.01;
  c.refresh_s = 1.0;
  PublishGate gate;
  gate.configure(c);
  RomSnapshot s = one_item();
  auto sent = run(gate, s, 0);
  REQUIRE(sent.size() == 2);  // TI 4 and lash 4
  CHECK(gate.withheld(ti4).reason == Withheld::none);
  CHECK(run(gate, s, s_ns / 10).empty());  // unchanged
  s.gear[3].ti.freq_hz *= 1.005;           // below the step
  CHECK(run(gate, s, 2 * s_ns / 10).empty());
  s.gear[3].ti.freq_hz = 4.41 * 1.02;  // beyond it
  sent = run(gate, s, 3 * s_ns / 10);
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].item == ti4);
  CHECK(sent[0].available);
  s.gear[3].lash.k_coast_nm_per_deg = 29.0;  // a stiffness step sends the lash item
  sent = run(gate, s, 4 * s_ns / 10);
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].item == lash4);
  sent = run(gate, s, s_ns);  // lash last sent at 0.4 s, TI at 0.3 s: neither refreshed yet...
  CHECK(sent.empty());
  sent = run(gate, s, 13 * s_ns / 10);  // ...TI 1 s after 0.3 s
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].item == ti4);
}

TEST_CASE("publish gate: an item gone implausible is withdrawn once") {
  PublishGate gate;
  RomSnapshot s = one_item();
  REQUIRE(run(gate, s, 0).size() == 2);
  s.gear[3].ti.n = 2;  // e.g. a state reload with fewer events
  auto sent = run(gate, s, s_ns / 10);
  REQUIRE(sent.size() == 1);
  CHECK(sent[0].item == ti4);
  CHECK_FALSE(sent[0].available);
  CHECK(run(gate, s, 5 * s_ns).size() == 1);  // the lash refreshes; the withdrawn TI stays silent
}

TEST_CASE("publish gate: the rate limit defers, never loses, and holds in every 1 s window") {
  PublishGateConfig c;
  c.max_frames_per_s = 10;
  c.refresh_s = 100.0;
  PublishGate gate;
  gate.configure(c);
  const RomSnapshot s = rom_fixture::full_snapshot();       // 40 shuffle items + 10 lash items = 60 frames
  std::vector<std::pair<std::int64_t, std::size_t>> sends;  // (time, frames)
  std::array<int, PublishGate::item_count> times_sent{};
  for (std::int64_t t = 0; t <= 8 * s_ns; t += s_ns / 4) {
    for (const PublishItem& p : run(gate, s, t)) {
      std::size_t slot = 0;
      while (!(PublishGate::item_at(slot) == p.item)) ++slot;
      ++times_sent[slot];
      sends.emplace_back(t, PublishGate::frames_of(p.item));
    }
  }
  for (int n : times_sent) CHECK(n == 1);  // every item exactly once: deferred, not lost
  CHECK(gate.pending() == 0);
  CHECK(gate.deferred_count() > 0);
  CHECK(gate.frames_sent() == 60);
  for (const auto& [t0, _] : sends) {
    std::size_t in_window = 0;
    for (const auto& [t, frames] : sends) in_window += (t >= t0 && t < t0 + s_ns) ? frames : 0U;
    CHECK(in_window <= 10);
  }
}

TEST_CASE("publish gate: bad settings are refused by name, update allocates nothing") {
  PublishGate gate;
  PublishGateConfig c;
  c.max_frames_per_s = 1;
  CHECK_THROWS_WITH(gate.configure(c), Catch::Contains("max_frames_per_s"));
  c = {};
  c.min_freq_hz = 20.0;
  CHECK_THROWS_WITH(gate.configure(c), Catch::Contains("min_freq_hz"));
  c = {};
  c.refresh_s = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(gate.configure(c), Catch::Contains("finite"));
  gate.configure({});
  const RomSnapshot s = rom_fixture::full_snapshot();
  std::array<PublishItem, PublishGate::item_count> buf{};
  std::size_t total = 0;
  counting_new::arm(true);
  for (std::int64_t t = 0; t < 5 * s_ns; t += s_ns / 10) total += gate.update(s, t, buf);
  counting_new::arm(false);
  CHECK(counting_new::count() == 0);
  CHECK(total > 0);
}

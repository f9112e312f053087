// Locating a mismatch (issue 10 step 2): band energies against scipy, then where a replay through
// a vehicle that lacks an effect of the recording puts its residual, and bad input.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bundled_configs.hpp"
#include "explain/locate.hpp"
#include "explain/replay.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

using namespace dl;
using explain::Band;
using explain::EventClass;
using explain::Trace;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

using bundled::analyzer;
using bundled::vehicle;

// Tip-ins and tip-outs in 4th gear from 60 km/h, default sensors, with 11 s of steady driving and
// of coasting between them so drive and coast segments exist too (they carry the noise floor).
const std::string scenario_text =
    "name: locate_check\nduration_s: 39.5\ngear: 4\nstart_speed_kph: 62\nseed: 7\ncalibration: normal\n"
    "profile:\n  type: pedal\n"
    "  t_s:   [0, 1, 1.1, 4, 4.1, 7, 7.1, 18, 18.1, 29, 29.1, 32, 32.1, 39.5]\n"
    "  value: [0, 0, 0.3, 0.3, 0, 0, 0.4, 0.4, 0, 0, 0.35, 0.35, 0, 0]\n";

const std::vector<can::CanFrame>& recording() {
  static const std::vector<can::CanFrame> frames = [] {
    const twin::ScenarioRun run = twin::load_scenario_text(scenario_text, "locate_check.yaml", vehicle());
    twin::Recorder rec(run, analyzer().dbc);
    std::vector<can::CanFrame> out;
    (void)rec.run([&](const can::CanFrame& f) { out.push_back(f); });
    return out;
  }();
  return frames;
}

explain::Replay replay_with(const twin::VehicleParams& p) {
  return explain::replay_frames(recording(), "locate_check", analyzer(), p);
}

void print(const char* label, const explain::Location& loc, std::size_t top = 10) {
  std::printf("%s: %s\n", label, loc.summary.c_str());
  std::size_t shown = 0;
  for (const explain::Cell& c : loc.cells) {
    if (!c.pooled()) continue;
    if (shown++ == top) break;
    std::printf("  %-16s %-6s %-8s value %.3e excess %.3e share %6.3f windows %zu\n",
                explain::trace_name(c.channel).data(), explain::event_class_name(c.event).data(),
                explain::band_name(c.band).data(), c.value, c.excess, c.share, c.windows);
  }
}

const explain::RomCompare* rom_at(const explain::Location& loc, detect::EventType type, int gear) {
  for (const explain::RomCompare& c : loc.rom) {
    if (c.type == type && c.gear == gear && !c.lockup) return &c;
  }
  return nullptr;
}

// The pooled cell of a channel with the largest value.
const explain::Cell* top_of(const explain::Location& loc, Trace t) {
  for (const explain::Cell& c : loc.cells) {
    if (c.pooled() && c.channel == t) return &c;  // ranked: the first is the largest
  }
  return nullptr;
}

bool is_speed(Trace t) {
  return t == Trace::tis_rpm || t == Trace::tos_rpm || t == Trace::diff_rpm || t == Trace::wheel_rpm ||
         t == Trace::engine_rpm;
}

}  // namespace

// scipy.signal.periodogram(x, fs, window='hann', detrend='constant', scaling='spectrum'), summed
// per band, from tests/explain/golden/band_energy.json (tools/explain/make_locate_golden.py).
TEST_CASE("locate: band energies match scipy's periodogram", "[explain][locate]") {
  std::ifstream in(source_dir + "/tests/explain/golden/band_energy.json");
  REQUIRE(in.good());
  const nlohmann::json golden = nlohmann::json::parse(in);
  REQUIRE(golden["cases"].size() == 3);
  for (const auto& c : golden["cases"]) {
    const auto x = c["x"].get<std::vector<double>>();
    const explain::BandEnergy e = explain::band_energy(x, c["rate_hz"].get<double>());
    INFO(c["name"].get<std::string>());
    CHECK(e.total == Approx(c["total"].get<double>()).epsilon(1e-9));
    for (std::size_t b = 0; b < explain::band_count; ++b) {
      const std::string name(explain::band_name(static_cast<Band>(b)));
      const double want = c["band"][name].get<double>();
      INFO(name << ": " << e.band[b] << " vs scipy " << want);
      CHECK(e.band[b] == Approx(want).epsilon(1e-9).margin(1e-12 * c["total"].get<double>()));
    }
  }
  const std::vector<double> bad = {1.0, std::numeric_limits<double>::quiet_NaN(), 2.0};
  CHECK(std::isnan(explain::band_energy(bad, 100.0).total));
}

// The largest pooled excess, over every channel and over the speed channels alone.
struct Peaks {
  double all = 0.0;
  double speeds = 0.0;
};
Peaks peaks(const explain::Location& loc) {
  Peaks p;
  for (const explain::Cell& c : loc.cells) {
    if (!c.pooled() || c.band == Band::slow) continue;  // slow: the open-loop drift, apart
    p.all = std::max(p.all, c.excess);
    if (is_speed(c.channel)) p.speeds = std::max(p.speeds, c.excess);
  }
  std::printf("largest pooled excess (slow band aside): %.3e, speed channels %.3e\n", p.all, p.speeds);
  return p;
}

// Bounds a mismatch breaks. Measured with the vehicle that made the recording: the largest pooled
// excess 8.6e-5 (prop torque, TO shuffle: the replay's own input-timing error), the speeds' under
// 1e-5; without the stiffness asymmetry 2.3e-4 and 6.3e-5; without the body coupling 0.26.
constexpr double outstanding_excess = 1.5e-4;
constexpr double outstanding_speed_excess = 2e-5;

TEST_CASE("locate: the twin's own recording replayed with its vehicle has no outstanding cell", "[explain][locate]") {
  const explain::Location loc = explain::locate(replay_with(vehicle()));
  print("same vehicle", loc);
  REQUIRE(!loc.empty());
  CHECK(loc.event_windows == 6);
  CHECK(loc.segments == 5);
  CHECK(loc.channels[explain::index(Trace::tis_rpm)].floor_windows == 5);
  double pooled = 0.0;
  for (const explain::Cell& c : loc.cells) {
    if (c.pooled()) pooled += c.share;
  }
  CHECK(pooled == Approx(1.0).epsilon(1e-12));
  const Peaks p = peaks(loc);
  CHECK(p.all < outstanding_excess);
  CHECK(p.speeds < outstanding_speed_excess);
  for (detect::EventType type : {detect::EventType::ti, detect::EventType::to}) {
    const explain::RomCompare* c = rom_at(loc, type, 4);
    REQUIRE(c);
    CHECK(c->shuffle_hz.recorded_count == 3);
    CHECK(c->shuffle_hz.simulated_count == 3);
    CHECK(std::abs(c->shuffle_hz.rel_diff) < 0.005);
  }
}

// Without the asymmetry the coast side is too stiff: the TO shuffle is off in frequency, so the
// speeds' residual sits in TO (or coast) windows in the shuffle band, and the analyzer's TO
// shuffle frequency differs far more than its TI one.
TEST_CASE("locate: a vehicle without the recording's stiffness asymmetry is located at TO shuffle",
          "[explain][locate]") {
  twin::VehicleParams symmetric = vehicle();
  symmetric.effects.stiffness_asymmetry = false;
  const explain::Location loc = explain::locate(replay_with(symmetric));
  print("symmetric", loc);
  REQUIRE(!loc.empty());
  const explain::Cell& top = loc.cells.front();
  REQUIRE(top.pooled());
  // The prop torque carries it most (its shuffle swing is a larger part of its signal than the
  // speeds'); among the speeds too the top cell is TO shuffle.
  CHECK((is_speed(top.channel) || top.channel == Trace::prop_torque_nm));
  CHECK((top.event == EventClass::to || top.event == EventClass::coast));
  CHECK(top.band == Band::shuffle);
  const explain::Cell* speed = nullptr;
  for (const explain::Cell& c : loc.cells) {
    if (c.pooled() && is_speed(c.channel) && !speed) speed = &c;
  }
  REQUIRE(speed);
  CHECK(speed->event == EventClass::to);
  CHECK(speed->band == Band::shuffle);
  const Peaks p = peaks(loc);
  CHECK(p.all > outstanding_excess);
  CHECK(p.speeds > outstanding_speed_excess);
  const explain::RomCompare* to = rom_at(loc, detect::EventType::to, 4);
  const explain::RomCompare* ti = rom_at(loc, detect::EventType::ti, 4);
  REQUIRE(to);
  REQUIRE(ti);
  std::printf("TO shuffle %.3f vs %.3f Hz (%+.2f %%), TI %.3f vs %.3f Hz (%+.2f %%)\n", to->shuffle_hz.recorded,
              to->shuffle_hz.simulated, 100 * to->shuffle_hz.rel_diff, ti->shuffle_hz.recorded,
              ti->shuffle_hz.simulated, 100 * ti->shuffle_hz.rel_diff);
  CHECK(std::abs(to->shuffle_hz.rel_diff) > 3.0 * std::abs(ti->shuffle_hz.rel_diff));
  CHECK(std::abs(to->shuffle_hz.rel_diff) > 0.01);
  CHECK(loc.summary.find("shuffle band") != std::string::npos);
  // The split cells partition the pooled ones: by gear, and by gear x lock-up, their values add up.
  std::size_t locked_to = 0;
  for (const explain::Cell& whole : loc.cells) {
    if (!whole.pooled()) continue;
    double by_gear = 0.0, by_lockup = 0.0;
    for (const explain::Cell& c : loc.cells) {
      if (c.pooled() || c.channel != whole.channel || c.event != whole.event || c.band != whole.band) continue;
      (c.lockup ? by_lockup : by_gear) += c.value;
      if (c.lockup == detect::LockupState::locked && c.gear == 4 && c.event == EventClass::to) ++locked_to;
    }
    CHECK(by_gear == Approx(whole.value).epsilon(1e-12));
    CHECK(by_lockup == Approx(whole.value).epsilon(1e-12));
  }
  CHECK(locked_to == explain::trace_count * explain::band_count);  // every TO event: gear 4, locked
  const auto detail = explain::located_detail_json(loc);
  CHECK(detail["split"].size() + explain::located_json(loc).size() == loc.cells.size());
  const auto json = explain::located_json(loc);
  REQUIRE(json.size() > 0);
  CHECK(json[0]["band"] == "shuffle");
  CHECK(json[0].size() == 4);
}

// Without the body mode the seat misses its ~1 Hz motion: the seat channel's largest cell is body.
TEST_CASE("locate: a vehicle without the body coupling is located in the seat's body band", "[explain][locate]") {
  twin::VehicleParams rigid = vehicle();
  rigid.effects.body_coupling = false;
  const explain::Location loc = explain::locate(replay_with(rigid));
  print("no body coupling", loc);
  const explain::Cell* seat = top_of(loc, Trace::seat_accel_mps2);
  REQUIRE(seat);
  CHECK(seat->band == Band::body);
  CHECK(loc.cells.front().channel == Trace::seat_accel_mps2);
  CHECK(peaks(loc).all > outstanding_excess);
}

// Events without a gear (0: unknown) count in the pooled cells once and in no gear split.
TEST_CASE("locate: events of unknown gear are pooled only", "[explain][locate]") {
  explain::Replay r = replay_with(vehicle());
  const explain::Location known = explain::locate(r);
  for (explain::ReplayEvent& e : r.events) e.gear = 0;
  const explain::Location unknown = explain::locate(r);
  REQUIRE(known.cells.size() > unknown.cells.size());
  std::size_t compared = 0;
  for (const explain::Cell& u : unknown.cells) {
    const bool event = u.event == EventClass::ti || u.event == EventClass::to || u.event == EventClass::sb;
    CHECK((u.pooled() || !event));
    for (const explain::Cell& k : known.cells) {
      if (!u.pooled() || !k.pooled() || k.channel != u.channel || k.event != u.event || k.band != u.band) continue;
      CHECK(u.value == Approx(k.value).epsilon(1e-12));
      ++compared;
    }
  }
  CHECK(compared == explain::located_json(known).size());
}

TEST_CASE("locate: no events and an all-NaN channel give a flagged result, no crash", "[explain][locate]") {
  explain::Replay r = replay_with(vehicle());
  r.events.clear();
  r.simulated_events.clear();
  for (double& v : r.recorded.value[explain::index(Trace::tis_rpm)]) v = std::nan("");
  const explain::Location loc = explain::locate(r);
  CHECK(loc.event_windows == 0);
  CHECK(loc.rom.empty());
  CHECK(loc.channels[explain::index(Trace::tis_rpm)].windows == 0);
  CHECK(loc.channels[explain::index(Trace::tis_rpm)].skipped == loc.segments);
  for (const explain::Cell& c : loc.cells) {
    CHECK(c.channel != Trace::tis_rpm);
    CHECK((c.event == EventClass::drive || c.event == EventClass::coast));
  }
  // Without prop torque no segment can be classed: nothing to locate, and the summary says so.
  for (double& v : r.recorded.value[explain::index(Trace::prop_torque_nm)]) v = std::nan("");
  const explain::Location none = explain::locate(r);
  CHECK(none.empty());
  CHECK(none.unclassed_segments > 0);
  CHECK(none.summary.find("nothing located") == 0);
  CHECK(explain::located_json(none).empty());
  explain::Replay empty;
  CHECK(explain::locate(empty).summary.find("nothing located") == 0);
}

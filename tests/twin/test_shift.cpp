// Gear changes in the twin: the turbine angle stays continuous through a shift, and the recorded
// TIS speed follows TOS x the new ratio shortly after it (no frozen tone wheel, no spike).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"
#include "twin_helpers.hpp"

using namespace dl::twin;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

struct Speeds {
  std::vector<double> t_s, tis_rpm, tos_rpm;
};

// The TCM's TIS and TOS as recorded on the bus.
Speeds record_speeds(const ScenarioRun& run) {
  auto parsed = dl::can::parse_dbc_file(source_dir + "/dbc/vehicle.dbc");
  REQUIRE(parsed.ok());
  const dl::can::Database& db = *parsed.database;
  const dl::can::Codec codec(db);
  Recorder rec(run, db);
  Speeds s;
  std::vector<dl::can::SignalValue> values(codec.max_signal_count());
  const double epoch = 1700000000.0;
  rec.run([&](const dl::can::CanFrame& f) {
    const auto* m = codec.find(f);
    if (m == nullptr) return;
    m->decode(f, values);
    double tis = -1.0, tos = -1.0;
    for (std::size_t i = 0; i < m->signal_count(); ++i) {
      if (m->signal_name(i) == "TransInputSpeed") tis = values[i].value;
      if (m->signal_name(i) == "TransOutputSpeed") tos = values[i].value;
    }
    if (tis < 0.0 || tos < 0.0) return;
    s.t_s.push_back(static_cast<double>(f.timestamp_ns) * 1e-9 - epoch);
    s.tis_rpm.push_back(tis);
    s.tos_rpm.push_back(tos);
  });
  return s;
}

}  // namespace

TEST_CASE("a shift keeps the turbine angle and the gear train's place in its lash", "[twin][sim][shift]") {
  const VehicleParams p = twin_test::vehicle();
  for (int to_gear : {4, 2}) {  // up and down
    INFO("3 -> " << to_gear);
    Simulator sim(p, 3);
    sim.initialise(60.0 / 3.6, 120.0);
    sim.advance(2.0);
    double d0 = 0.0, w0 = 0.0;
    sim.model().lash_deflection(lash_trans, sim.state(), d0, w0);
    const double torque0 = contact_torque(sim.model().lash(lash_trans), d0, 0.0);
    const StateVec before = sim.state();
    sim.set_gear(to_gear);
    const StateVec& after = sim.state();
    CHECK(after[dof_tis] == before[dof_tis]);
    CHECK(after[dof_piston] == before[dof_piston]);
    CHECK(after[dof_tos] == before[dof_tos]);
    double d1 = 0.0, w1 = 0.0;
    sim.model().lash_deflection(lash_trans, after, d1, w1);
    CHECK(contact_torque(sim.model().lash(lash_trans), d1, 0.0) == Approx(torque0).epsilon(1e-9));
    CHECK(w1 == Approx(0.0).margin(1e-9));
    CHECK(after[vel(dof_tis)] ==
          Approx(p.transmission.ratios[static_cast<std::size_t>(to_gear - 1)] * after[vel(dof_tos)]));
  }
}

TEST_CASE("recorded TIS follows TOS x ratio within 2 % from 0.3 s after every shift", "[twin][recording][shift]") {
  // Up through 4th, 5th and 6th and back down to 5th at a steady pedal: before the fix the TIS
  // tone wheel stood still for seconds after each upshift (the turbine angle jumped back by
  // (1 - i_new / i_old) of its whole travel) and jumped ahead on a downshift.
  const std::string yaml =
      "name: shifts\nduration_s: 26\ngear: 3\nstart_speed_kph: 50\nseed: 3\n"
      "gear_schedule:\n  - {t_s: 5, gear: 4}\n  - {t_s: 10, gear: 5}\n  - {t_s: 15, gear: 6}\n  - {t_s: 21, gear: 5}\n"
      "profile:\n  type: pedal\n  t_s: [0, 26]\n  value: [0.3, 0.3]\n";
  const ScenarioRun run = load_scenario_text(yaml, "shifts.yaml", twin_test::vehicle());
  const Speeds s = record_speeds(run);
  REQUIRE(s.t_s.size() > 2000);
  const auto& sched = run.scenario.gear_schedule;
  const auto& ratios = run.params.transmission.ratios;
  for (std::size_t k = 0; k < sched.size(); ++k) {
    const double from = sched[k].t_s + 0.3;
    const double until = k + 1 < sched.size() ? sched[k + 1].t_s : run.scenario.duration_s;
    const double ratio = ratios[static_cast<std::size_t>(sched[k].gear - 1)];
    double worst = 0.0, worst_t = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < s.t_s.size(); ++i) {
      if (s.t_s[i] < from || s.t_s[i] >= until || s.tos_rpm[i] < 100.0) continue;
      const double err = std::abs(s.tis_rpm[i] / (s.tos_rpm[i] * ratio) - 1.0);
      if (err > worst) {
        worst = err;
        worst_t = s.t_s[i];
      }
      ++n;
    }
    INFO("gear " << sched[k].gear << " from " << from << " s: worst TIS/(TOS x ratio) - 1 = " << 100.0 * worst
                 << " % at " << worst_t << " s over " << n << " samples");
    CHECK(n > 300);
    CHECK(worst < 0.02);
  }
}

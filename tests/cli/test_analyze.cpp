// test_analyze.cpp — `driveline analyze` run as a person runs it, on the bundled twin recordings
// (data/recordings, made by tools/twin/make_recordings.sh), scored against their truth JSON with
// the accuracy criteria of issue 4. Needs the driveline binary (target driveline_cli).
//
// Every criterion must pass: the twin's truth is the linearisation of what it integrates (damper
// friction included) and its shifts keep the turbine's tone wheel honest.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "run_tool.hpp"

namespace {

using json = nlohmann::ordered_json;  // keeps the file's key order

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string config = source_dir + "/config/analyzer.yaml";

using run_tool::driveline;
using run_tool::read_file;
using run_tool::Run;
using run_tool::temp_path;

struct Result {
  json out;
  json truth;
};

// Analyses one bundled recording (decompressed through a pipe) with an analyzer file (the
// bundled one unless given), once per test run.
const Result& analysed(const std::string& name, const std::string& with = config) {
  static std::map<std::string, Result> cache;
  const std::string key = name + "|" + with;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const std::string base = source_dir + "/data/recordings/" + name;
  const std::string out = temp_path(name + ".json");
  const Run r = driveline("analyze --config " + with + " --log - --json " + out + " -q", "xz -dc " + base + ".log.xz");
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  Result res;
  res.out = json::parse(read_file(out));
  res.truth = json::parse(read_file(base + ".truth.json"));
  std::filesystem::remove(out);
  return cache.emplace(key, std::move(res)).first->second;
}

const std::vector<std::string> road_runs{"road_g3_56", "road_g4_73", "road_g5_73", "road_g6_88"};
// The same drives measured with rough production sensors (config/scenarios/rough_g*.yaml).
const std::vector<std::string> rough_runs{"rough_g3_56", "rough_g4_73", "rough_g5_73", "rough_g6_88"};
std::vector<std::string> both_sets() {
  std::vector<std::string> v = road_runs;
  v.insert(v.end(), rough_runs.begin(), rough_runs.end());
  return v;
}

struct Score {
  std::size_t tp = 0, fp = 0, fn = 0;
  double max_error_s = 0.0;
};

Score score(const json& events, const json& truth) {
  Score s;
  std::vector<bool> used(events.size(), false);
  for (const auto& t : truth) {
    std::size_t best = events.size();
    double best_d = 0.2;
    for (std::size_t i = 0; i < events.size(); ++i) {
      if (used[i] || events[i]["type"] != t["type"]) continue;
      const double d = std::abs(events[i]["t_s"].get<double>() - t["t_s"].get<double>());
      if (d < best_d) {
        best_d = d;
        best = i;
      }
    }
    if (best == events.size()) {
      ++s.fn;
      continue;
    }
    used[best] = true;
    ++s.tp;
    s.max_error_s = std::max(s.max_error_s, best_d);
  }
  s.fp = static_cast<std::size_t>(std::count(used.begin(), used.end(), false));
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double stddev(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : 0.0;
}

// Per-event estimates of one kind ("TI"/"TO") in one gear.
std::vector<double> values(const json& events, const std::string& type, int gear, const char* key) {
  std::vector<double> v;
  for (const auto& e : events) {
    if (e["type"] == type && e["gear"] == gear && e[key].is_number()) v.push_back(e[key].get<double>());
  }
  return v;
}

}  // namespace

TEST_CASE("analyze writes exactly the documented JSON keys and a summary table", "[analyze][cli]") {
  const Result& r = analysed("road_g3_56");
  const json& j = r.out;
  std::vector<std::string> top;
  for (const auto& [k, v] : j.items()) top.push_back(k);
  CHECK(top == std::vector<std::string>{"events", "rom", "diagnostics"});
  REQUIRE(!j["events"].empty());
  const std::vector<std::string> event_keys{
      "type",           "t_s",         "gear",      "ramp_rate_nm_s", "peak_torque_nm", "slip_factor", "tcc",
      "lockup",         "pp_tiss_rpm", "pp_seat_g", "lash_crossings", "impact_side",    "freq_hz",     "zeta",
      "shuffle_signal", "vdv",         "twvdv"};
  for (const auto& e : j["events"]) {
    std::vector<std::string> keys;
    for (const auto& [k, v] : e.items()) keys.push_back(k);
    CHECK(keys == event_keys);
  }
  REQUIRE(j["rom"].contains("3"));
  std::vector<std::string> rom_keys;
  for (const auto& [k, v] : j["rom"]["3"].items()) rom_keys.push_back(k);
  CHECK(rom_keys == std::vector<std::string>{"ti", "to", "ti_open", "to_open", "lash_deg", "lash_std_deg", "lash_n",
                                             "k_drive_nm_deg", "k_coast_nm_deg", "lash_ci95_deg", "lash_birge_ratio",
                                             "lash_status"});
  for (const char* side : {"ti", "to"}) {
    std::vector<std::string> keys;
    for (const auto& [k, v] : j["rom"]["3"][side].items()) keys.push_back(k);
    CHECK(keys == std::vector<std::string>{"freq_hz", "zeta", "std_hz", "n", "freq_ci95_hz", "zeta_ci95", "status"});
  }
  const json& d = j["diagnostics"];
  for (const char* k :
       {"frames", "unknown_ids", "decode_failures", "channels", "detector", "shuffle", "lash", "rom", "vdv", "dropped"})
    CHECK(d.contains(k));
  CHECK(d["frames"].get<std::uint64_t>() == d["log"]["lines"].get<std::uint64_t>());

  const Run table = driveline("analyze --config " + config + " --log -",
                              "xz -dc " + source_dir + "/data/recordings/road_g3_56.log.xz");
  CHECK(table.exit_code == 0);
  CHECK(table.out.find("TI") != std::string::npos);
  CHECK(table.out.find("gear lockup | TI f_Hz") != std::string::npos);
  CHECK(table.out.find("triggers TI") != std::string::npos);
}

TEST_CASE("analyze: a bad configuration or log is an error naming it, exit 2", "[analyze][cli]") {
  const std::string bad = temp_path("bad.yaml");
  std::ofstream(bad) << "dbc: " << source_dir
                     << "/dbc/vehicle.dbc\nchannels:\n  tiss_rpm: {message: Nope, signal: TransInputSpeed}\n";
  const Run r = driveline("analyze --config " + bad + " --log /dev/null");
  CHECK(r.exit_code == 2);
  CHECK(r.err.find(bad + ":3: channels.tiss_rpm: message 'Nope' is not in") != std::string::npos);
  std::filesystem::remove(bad);
  const Run missing = driveline("analyze --config " + config + " --log /nonexistent/rec.log");
  CHECK(missing.exit_code == 2);
  CHECK(missing.err.find("/nonexistent/rec.log") != std::string::npos);
}

TEST_CASE("analyze: malformed log lines are reported with file:line and give exit 1", "[analyze][cli]") {
  const std::string log = temp_path("broken.log");
  const std::string head = "xz -dc " + source_dir + "/data/recordings/road_g3_56.log.xz | head -3000";
  REQUIRE(std::system((head + " > " + log + " && echo 'garbage line' >> " + log).c_str()) == 0);
  const Run r = driveline("analyze --config " + config + " --log " + log + " -q");
  CHECK(r.exit_code == 1);
  CHECK(r.err.find(log + ":3001:") != std::string::npos);
  std::filesystem::remove(log);
}

TEST_CASE("events on the bundled road runs: precision and recall >= 0.98, trigger error <= 30 ms",
          "[analyze][accuracy]") {
  Score all;
  for (const auto& name : road_runs) {
    const Result& r = analysed(name);
    const Score s = score(r.out["events"], r.truth["events"]);
    INFO(name << ": tp " << s.tp << " fp " << s.fp << " fn " << s.fn << " max error " << s.max_error_s * 1e3 << " ms");
    CHECK(s.max_error_s <= 0.030);
    all.tp += s.tp;
    all.fp += s.fp;
    all.fn += s.fn;
  }
  const double precision = static_cast<double>(all.tp) / static_cast<double>(all.tp + all.fp);
  const double recall = static_cast<double>(all.tp) / static_cast<double>(all.tp + all.fn);
  INFO("precision " << precision << " recall " << recall);
  CHECK(precision >= 0.98);
  CHECK(recall >= 0.98);
}

TEST_CASE("events on the bundled mixed drive (gear changes): precision and recall >= 0.98", "[analyze][accuracy]") {
  // Until the twin's shift kept the turbine angle, the recorded TIS stood still for seconds after
  // every upshift and the tip-ins in 4th-6th were rejected (rejected_ratio).
  const Result& r = analysed("mixed_drive");
  const Score s = score(r.out["events"], r.truth["events"]);
  INFO("tp " << s.tp << " fp " << s.fp << " fn " << s.fn << "; rejected_ratio "
             << r.out["diagnostics"]["detector"]["rejected_ratio"]);
  CHECK(s.fp == 0);
  CHECK(static_cast<double>(s.tp) / static_cast<double>(s.tp + s.fn) >= 0.98);
}

TEST_CASE("shuffle per gear 3-6, both sensor sets: per-event std <= 5 % and damping within 25 % of truth",
          "[analyze][accuracy]") {
  for (const auto& name : both_sets()) {
    const Result& r = analysed(name);
    for (const auto& [gear, t] : r.truth["gears"].items()) {
      for (const std::string kind : {"ti", "to"}) {
        const std::string type = kind == "ti" ? "TI" : "TO";
        const auto f = values(r.out["events"], type, std::stoi(gear), "freq_hz");
        const auto z = values(r.out["events"], type, std::stoi(gear), "zeta");
        const double tf = t[kind + "_freq_hz"].get<double>();
        const double tz = t[kind + "_zeta"].get<double>();
        INFO(name << " gear " << gear << " " << type << ": " << f.size() << " estimates");
        REQUIRE(f.size() >= 2);
        INFO("std " << 100.0 * stddev(f) / tf << " % of truth; zeta median " << median(z) << " truth " << tz);
        CHECK(stddev(f) <= 0.05 * tf);
        CHECK(std::abs(median(z) - tz) <= 0.25 * tz);
      }
    }
  }
}

TEST_CASE("shuffle per gear 3-6, both sensor sets: |median - truth| <= 2 % for TI and TO", "[analyze][accuracy]") {
  // Was +1.5 % (3rd) to +4.5 % (6th TO) while the truth left out the lock-up damper's friction,
  // whose Dahl stiffness the small shuffle oscillation sees.
  for (const auto& name : both_sets()) {
    const Result& r = analysed(name);
    for (const auto& [gear, t] : r.truth["gears"].items()) {
      for (const std::string kind : {"ti", "to"}) {
        const auto f = values(r.out["events"], kind == "ti" ? "TI" : "TO", std::stoi(gear), "freq_hz");
        REQUIRE(!f.empty());
        const double tf = t[kind + "_freq_hz"].get<double>();
        INFO(name << " gear " << gear << " " << kind << ": median " << median(f) << " truth " << tf << " ("
                  << 100.0 * (median(f) - tf) / tf << " %)");
        CHECK(std::abs(median(f) - tf) <= 0.02 * tf);
      }
    }
  }
}

TEST_CASE("shuffle, both sensor sets: the TI/TO frequency order of the truth is recovered in every gear",
          "[analyze][accuracy]") {
  // The twin's hypoid coast ratio puts TO about 3 % below TI (tools/twin/calibrate_vehicle.sh);
  // with a fitted ratio it was 0.2 % and the order flipped in 3rd, 5th and 6th.
  for (const auto& name : both_sets()) {
    const Result& r = analysed(name);
    for (const auto& [gear, t] : r.truth["gears"].items()) {
      const auto ti = values(r.out["events"], "TI", std::stoi(gear), "freq_hz");
      const auto to = values(r.out["events"], "TO", std::stoi(gear), "freq_hz");
      REQUIRE(!ti.empty());
      REQUIRE(!to.empty());
      const bool truth_ti_higher = t["ti_freq_hz"].get<double>() > t["to_freq_hz"].get<double>();
      INFO(name << " gear " << gear << ": TI " << median(ti) << " TO " << median(to));
      CHECK((median(ti) > median(to)) == truth_ti_higher);
    }
  }
}

TEST_CASE(
    "rough sensors: the per-gear ROM shuffle comes from >= 10 events within 2 %, "
    "which TIS alone does not give",
    "[analyze][accuracy]") {
  // The rough set's TIS is a 36-tooth wheel with 1 % edge error: ~2 rpm of noise against a TI
  // ring of ~8 rpm that fades in 0.3 s, so most TI fits on it alone fall below the quality gate.
  // `shuffle.signal: auto` takes, per event, the best fit of TIS, prop torque and (lock-up
  // locked) engine speed.
  const std::string tis_only = temp_path("analyzer_tis.yaml");
  {
    std::string text = read_file(config);
    const std::string key = "  signal: auto";
    const auto at = text.find(key);
    REQUIRE(at != std::string::npos);
    text.replace(at, key.size(), "  signal: tis ");
    text = "# analyzer.yaml with the shuffle on TIS alone\n" + text;
    const auto dbc = text.find("dbc: ../dbc/");
    REQUIRE(dbc != std::string::npos);
    text.replace(dbc, 12, "dbc: " + source_dir + "/dbc/");
    std::ofstream(tis_only) << text;
  }
  int tis_short = 0;
  for (const auto& name : rough_runs) {
    const Result& r = analysed(name);
    const json& tis_json = analysed(name, tis_only).out;
    for (const auto& [gear, t] : r.truth["gears"].items()) {
      for (const std::string kind : {"ti", "to"}) {
        const json& rom = r.out["rom"][gear][kind];
        const double tf = t[kind + "_freq_hz"].get<double>();
        INFO(name << " gear " << gear << " " << kind << ": ROM " << rom.dump());
        REQUIRE(rom["freq_hz"].is_number());
        CHECK(rom["n"].get<int>() >= 10);
        CHECK(std::abs(rom["freq_hz"].get<double>() - tf) <= 0.02 * tf);
        const json& alone = tis_json["rom"][gear][kind];
        if (kind == "ti" && (!alone["freq_hz"].is_number() || alone["n"].get<int>() < 5)) ++tis_short;
      }
    }
  }
  CHECK(tis_short >= 3);  // TIS alone: fewer than 5 TI estimates in most gears
  std::filesystem::remove(tis_only);
}

TEST_CASE("a counted downstream speed too coarse for the lash is named in a warning, a fine one is not",
          "[analyze][accuracy]") {
  const auto coarse = [](const Result& r) {
    std::vector<std::string> found;
    for (const auto& w : r.out["diagnostics"]["warnings"]) {
      if (w["kind"] == "coarse_speed") found.push_back(w["message"].get<std::string>());
    }
    return found;
  };
  for (const auto& name : road_runs) CHECK(coarse(analysed(name)).empty());
  // rough_g4_73: a 40-tooth ring gear counted over 10 ms is 150 rpm a count, 9 deg at the ring,
  // 9 x 3.55 x 1.769 = 56.5 deg at the TIS plane.
  const auto w = coarse(analysed("rough_g4_73"));
  REQUIRE(w.size() == 1);
  INFO(w[0]);
  CHECK(w[0].find("diff_speed_rpm") != std::string::npos);
  CHECK(w[0].find("150 rpm") != std::string::npos);
  CHECK(w[0].find("56.5 deg at the TIS plane in gear 4") != std::string::npos);
  // The same drive four times end to end: each seam is a recurring jump of the counted speed,
  // seen more than three times but rarely, and it is not the count.
  const std::string out = temp_path("rough_g4_73_x4.json");
  const Run four =
      driveline("analyze --config " + config + " --log - --json " + out + " -q",
                "for i in 0 1 2 3; do xz -dc " + source_dir +
                    "/data/recordings/rough_g4_73.log.xz | awk -v off=$((i*143)) "
                    "'{ t = substr($1, 2, length($1) - 2) + off; printf \"(%.6f) %s %s\\n\", t, $2, $3 }'; "
                    "done");
  INFO(four.err);
  REQUIRE(four.exit_code == 0);
  const auto w4 = coarse(Result{json::parse(read_file(out)), {}});
  std::filesystem::remove(out);
  REQUIRE(w4.size() == 1);
  INFO(w4[0]);
  CHECK(w4[0].find("150 rpm") != std::string::npos);
  CHECK(w4[0].find("56.5 deg at the TIS plane in gear 4") != std::string::npos);
}

TEST_CASE("lash per gear within 10 % of the twin's total rear-path lash (2WD)", "[analyze][accuracy]") {
  for (const auto& name : road_runs) {
    const Result& r = analysed(name);
    for (const auto& [gear, t] : r.truth["gears"].items()) {
      const json& rom = r.out["rom"][gear];
      INFO(name << " gear " << gear << ": lash " << rom["lash_deg"] << " truth " << t["lash_deg"] << " n "
                << rom["lash_n"]);
      REQUIRE(rom["lash_deg"].is_number());
      CHECK(std::abs(rom["lash_deg"].get<double>() - t["lash_deg"].get<double>()) <=
            0.10 * t["lash_deg"].get<double>());
    }
  }
}

TEST_CASE("mixed drive: every (gear, TI/TO, lock-up state) ROM bucket within 2 % of its own events' truth",
          "[analyze][accuracy]") {
  // Its tip-ins run at 34-44 km/h and 1170-2270 rpm on the pedal, where the torque map is steep:
  // held against the per-gear truth (72 km/h, open-loop engine) 6th-gear TI was 3.3 % low. Each
  // event's truth is its own operating point with the ECU's torque loop closed (modal.hpp).
  const Result& r = analysed("mixed_drive");
  const json& truth = r.truth["events"];
  // The truth event an analyzer event found (same type, nearest within 0.2 s), or null.
  const auto truth_of = [&](const json& e) -> const json* {
    const json* best = nullptr;
    double best_d = 0.2;
    for (const auto& t : truth) {
      const double d = std::abs(t["t_s"].get<double>() - e["t_s"].get<double>());
      if (t["type"] == e["type"] && d < best_d) {
        best_d = d;
        best = &t;
      }
    }
    return best;
  };
  int buckets = 0;
  for (const auto& [gear, rom] : r.out["rom"].items()) {
    for (const std::string key : {"ti", "to", "ti_open", "to_open"}) {
      if (!rom[key]["freq_hz"].is_number()) continue;
      const bool open = key.ends_with("_open");
      const std::string type = key.starts_with("ti") ? "TI" : "TO";
      std::vector<double> own;
      for (const auto& e : r.out["events"]) {
        if (e["type"] != type || e["gear"] != std::stoi(gear) || !e["freq_hz"].is_number()) continue;
        if ((e["lockup"] == "open") != open) continue;
        const json* t = truth_of(e);
        INFO("gear " << gear << " " << key << " event at " << e["t_s"]);
        REQUIRE(t != nullptr);
        REQUIRE((*t)["shuffle_freq_hz"].is_number());
        CHECK((*t)["lockup"] == e["lockup"]);  // the twin files it where the analyzer does
        own.push_back((*t)["shuffle_freq_hz"].get<double>());
      }
      REQUIRE(!own.empty());
      const double f = rom[key]["freq_hz"].get<double>(), tf = median(own);
      INFO("gear " << gear << " " << key << ": ROM " << f << " Hz, own truth " << tf << " Hz over " << own.size()
                   << " events (" << 100.0 * (f - tf) / tf << " %)");
      CHECK(std::abs(f - tf) <= 0.02 * tf);
      ++buckets;
    }
  }
  CHECK(buckets >= 8);  // TI and TO in each of gears 3-6
}

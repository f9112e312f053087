// test_six_speed.cpp — `driveline analyze` on a vehicle that is not the twin pickup (issue 7): a
// 6-speed with invented ratios, final drive and tire, on a DBC of its own (tests/cli/data/
// six_speed_motorola.dbc: other message and signal names, other units, Motorola byte order).
//
// The recording is the twin's (its transmission given the six invented ratios, driven in 3rd),
// made in-process on dbc/vehicle.dbc and translated frame by frame: each bound signal decoded with
// the vehicle.dbc codec and re-encoded into the Motorola DBC's message. The analyzer file binds
// the channels to the new names and carries the six ratios; nothing of the twin's vehicle file
// reaches it. Needs the driveline binary (target driveline_cli).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "can/candump.hpp"
#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "run_tool.hpp"
#include "twin/params.hpp"
#include "twin/recorder.hpp"
#include "twin/scenario.hpp"

namespace {

using json = nlohmann::ordered_json;
using run_tool::driveline;
using run_tool::read_file;
using run_tool::Run;
using run_tool::temp_path;

const std::string source_dir = DRIVELINE_SOURCE_DIR;
const std::string six_dbc = source_dir + "/tests/cli/data/six_speed_motorola.dbc";

// Invented: a 6-speed whose 3rd is far from the pickup's (2.146), so a ratio borrowed from the
// twin's file would put TOS-plane speeds off by 30 % and the gear detection off.
constexpr std::array<double, 6> six_ratios{4.12, 2.31, 1.54, 1.17, 0.89, 0.71};
constexpr double six_final_drive = 3.73;
constexpr double six_tire_m = 0.38;
constexpr double rpm_to_rad_s = 2.0 * std::numbers::pi / 60.0;
constexpr double g_mps2 = 9.80665;

// vehicle.dbc signal -> six-speed DBC signal, physical value times `scale` (unit change).
struct Route {
  const char* from_message;
  const char* from_signal;
  const char* to_message;
  const char* to_signal;
  double scale;
};

const std::vector<Route> routes{
    {"ECM_EngineSpeedTorque", "EngineSpeed", "PCM_Engine", "PcmEngineRpm", 1.0},
    {"ECM_EngineSpeedTorque", "EngineTorqueRequest", "PCM_Engine", "PcmTorqueDemand", 1.0},
    {"TCM_ShaftSpeeds", "TransInputSpeed", "GBX_ShaftRates", "GbxInputRate", rpm_to_rad_s},
    {"TCM_ShaftSpeeds", "TransOutputSpeed", "GBX_ShaftRates", "GbxOutputRate", rpm_to_rad_s},
    {"TCM_Status", "GearEngaged", "GBX_State", "GbxGearActual", 1.0},
    {"TCM_Status", "TccState", "GBX_State", "GbxLockupState", 1.0},
    {"TCM_Status", "DriveMode", "GBX_State", "GbxShiftProgram", 1.0},
    {"DAQ_DiffSpeedPropTorque", "DiffSpeed", "LOG_Driveline", "LogRingGearRpm", 1.0},
    {"DAQ_DiffSpeedPropTorque", "PropShaftTorque", "LOG_Driveline", "LogPropTorque", 1.0},
    {"ABS_WheelSpeeds", "WheelSpeedRL", "BRK_WheelRates", "BrkWheelLeftRear", 1.0},
    {"ABS_WheelSpeeds", "WheelSpeedRR", "BRK_WheelRates", "BrkWheelRightRear", 1.0},
    {"ABS_VehicleSpeed", "VehicleSpeed", "BRK_Velocity", "BrkVehicleVelocity", 1.0 / 3.6},
    {"ECM_Pedal", "AccelPedalPosition", "PCM_Accel", "PcmAccelPedal", 1.0},
    {"DAQ_SeatTrackAccel", "SeatTrackAccelX", "LOG_CabAccel", "LogCabAccelLong", 1.0 / g_mps2},
};

dl::can::Database parse(const std::string& path) {
  dl::can::DbcParseResult r = dl::can::parse_dbc_file(path);
  INFO(path);
  REQUIRE(r.ok());
  return std::move(*r.database);
}

// The twin pickup with the six invented ratios (gears 7-10 are never driven; the twin needs ten).
dl::twin::VehicleParams six_speed_twin() {
  dl::twin::VehicleParams p = dl::twin::load_vehicle_yaml(source_dir + "/config/vehicle.yaml");
  for (std::size_t g = 0; g < six_ratios.size(); ++g) p.transmission.ratios[g] = six_ratios[g];
  p.differential.ratio = six_final_drive;
  p.tire.rolling_radius_m = six_tire_m;
  return p;
}

struct Recording {
  std::string log_path;
  json truth;
  std::size_t frames = 0;
};

// Simulates 3rd-gear tip-ins, tip-outs and stabs and writes them as a candump log on the Motorola
// DBC. Every routed value must encode (no clamping hides a wrong scale).
Recording record_six_speed() {
  const std::string scenario =
      "name: six_speed_g3\nduration_s: 30\ngear: 3\nseed: 17\n"
      "procedure: {centre_speed_kph: 56, band_kph: 6, tip_in_pedal: 0.35, stab_pedal: 0.5, stab_s: 0.5}\n";
  const dl::twin::ScenarioRun run = dl::twin::load_scenario_text(scenario, "six_speed_g3.yaml", six_speed_twin());
  const dl::can::Database from_db = parse(source_dir + "/dbc/vehicle.dbc");
  const dl::can::Database to_db = parse(six_dbc);
  const dl::can::Codec from(from_db);
  const dl::can::Codec to(to_db);

  for (const Route& r : routes) {
    INFO(r.from_message << "." << r.from_signal << " -> " << r.to_message << "." << r.to_signal);
    REQUIRE(from.find(r.from_message) != nullptr);
    REQUIRE(from.find(r.from_message)->signal_index(r.from_signal) != dl::can::no_signal);
    REQUIRE(to.find(r.to_message) != nullptr);
    REQUIRE(to.find(r.to_message)->signal_index(r.to_signal) != dl::can::no_signal);
  }

  Recording rec;
  rec.log_path = temp_path("six_speed.log");
  dl::can::CandumpWriter writer(rec.log_path);
  std::vector<dl::can::SignalValue> values(from.max_signal_count());
  std::size_t failures = 0;
  dl::twin::Recorder recorder(run, from_db);
  recorder.run([&](const dl::can::CanFrame& f) {
    const dl::can::MessageCodec* src = from.find(f);
    if (src == nullptr) return;
    src->decode(f, values);
    const dl::can::MessageCodec* dst = nullptr;
    dl::can::CanFrame out{};
    for (const Route& r : routes) {
      if (src->name() != r.from_message) continue;
      if (dst == nullptr) {
        dst = to.find(r.to_message);
        dst->init_frame(out);
        out.timestamp_ns = f.timestamp_ns;
      }
      const double v = values[static_cast<std::size_t>(src->signal_index(r.from_signal))].value * r.scale;
      if (!dst->set_physical(out, static_cast<std::size_t>(dst->signal_index(r.to_signal)), v)) ++failures;
    }
    if (dst == nullptr) return;  // background traffic: not on this vehicle's bus
    writer.write(out, "can0");
    ++rec.frames;
  });
  writer.close();
  CHECK(failures == 0);
  rec.truth = recorder.truth();
  return rec;
}

const Recording& six_speed() {
  static const Recording r = record_six_speed();
  return r;
}

// The analyzer file for the six-speed: channels bound to the Motorola DBC's names, its ratios.
std::string six_gears() {
  std::string gears;
  for (const double r : six_ratios) gears += (gears.empty() ? "" : ", ") + std::to_string(r);
  return gears;
}

std::string analyzer_yaml(bool with_final_drive, const std::string& gears = six_gears()) {
  std::string s = "dbc: " + six_dbc + "\n";
  s += "vehicle:\n  gear_ratios: [" + gears + "]\n  reverse_ratio: 3.9\n";
  if (with_final_drive) s += "  final_drive: " + std::to_string(six_final_drive) + "\n";
  s += "  tire_rolling_radius_m: " + std::to_string(six_tire_m) + "\n";
  s += "channels:\n"
       "  pedal_pct: {message: PCM_Accel, signal: PcmAccelPedal}\n"
       "  engine_torque_nm: {message: PCM_Engine, signal: PcmTorqueDemand}\n"
       "  engine_speed_rpm: {message: PCM_Engine, signal: PcmEngineRpm}\n"
       "  tiss_rpm: {message: GBX_ShaftRates, signal: GbxInputRate}\n"
       "  toss_rpm: {message: GBX_ShaftRates, signal: GbxOutputRate}\n"
       "  diff_speed_rpm: {message: LOG_Driveline, signal: LogRingGearRpm}\n"
       "  wheel_rl_rpm: {message: BRK_WheelRates, signal: BrkWheelLeftRear}\n"
       "  wheel_rr_rpm: {message: BRK_WheelRates, signal: BrkWheelRightRear}\n"
       "  prop_torque_nm: {message: LOG_Driveline, signal: LogPropTorque}\n"
       "  gear: {message: GBX_State, signal: GbxGearActual}\n"
       "  tcc_locked: {message: GBX_State, signal: GbxLockupState}\n"
       "  seat_accel_x_g: {message: LOG_CabAccel, signal: LogCabAccelLong}\n"
       "  vehicle_speed_kph: {message: BRK_Velocity, signal: BrkVehicleVelocity}\n"
       "  drive_mode: {message: GBX_State, signal: GbxShiftProgram}\n"
       "detector: {pedal_on_pct: 5, pedal_off_pct: 4, sb_max_s: 1}\n"
       "shuffle: {method: pencil, signal: tis}\n";
  return s;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = temp_path(name);
  std::ofstream(path) << text;
  return path;
}

// `driveline analyze` of the six-speed recording with the analyzer file `yaml`: exit 0 and its JSON.
json analyze_six_speed(const std::string& name, const std::string& yaml) {
  const std::string cfg = write_temp(name + ".yaml", yaml);
  const std::string out = temp_path(name + ".json");
  const Run run = driveline("analyze --config " + cfg + " --log " + six_speed().log_path + " --json " + out + " -q");
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  json j = json::parse(read_file(out));
  std::filesystem::remove(out);
  std::filesystem::remove(cfg);
  return j;
}

}  // namespace

TEST_CASE("the six-speed DBC is Motorola throughout and shares no name with dbc/vehicle.dbc",
          "[analyze][cli][six_speed]") {
  const dl::can::Database six = parse(six_dbc);
  const dl::can::Database pickup = parse(source_dir + "/dbc/vehicle.dbc");
  REQUIRE(six.messages.size() == 8);
  for (const auto& m : six.messages) {
    INFO(m.name);
    CHECK(pickup.find_message(m.name) == nullptr);
    CHECK(pickup.find_message(m.id, false) == nullptr);
    for (const auto& s : m.signals) CHECK(s.byte_order == dl::can::ByteOrder::big_endian);
  }
}

TEST_CASE("analyze on a 6-speed with its own Motorola DBC finds the 3rd-gear events and the twin's shuffle",
          "[analyze][cli][six_speed]") {
  const Recording& r = six_speed();
  REQUIRE(r.frames > 10000);
  const json j = analyze_six_speed("six_speed", analyzer_yaml(true));

  CHECK(j["diagnostics"]["unknown_ids"] == 0);
  CHECK(j["diagnostics"]["decode_failures"] == 0);
  const json& truth_events = r.truth["events"];
  REQUIRE(truth_events.size() >= 6);
  // Every truth event found within 30 ms, in 3rd (the gear channel and TIS/TOS agree with the
  // invented ratio, else the detector rejects the window), and nothing extra.
  std::size_t matched = 0;
  for (const auto& t : truth_events) {
    for (const auto& e : j["events"]) {
      if (e["type"] == t["type"] && std::abs(e["t_s"].get<double>() - t["t_s"].get<double>()) <= 0.030) {
        ++matched;
        break;
      }
    }
  }
  CHECK(matched == truth_events.size());
  CHECK(j["events"].size() == truth_events.size());
  for (const auto& e : j["events"]) CHECK(e["gear"] == 3);
  CHECK(j["diagnostics"]["detector"]["rejected_ratio"] == 0);

  // The ROM's shuffle in 3rd within 3 % of the twin's modal truth for this vehicle.
  const json& truth = r.truth["gears"]["3"];
  REQUIRE(j["rom"].contains("3"));
  for (const std::string side : {"ti", "to"}) {
    const json& rom = j["rom"]["3"][side];
    const double tf = truth[side + "_freq_hz"].get<double>();
    INFO(side << ": ROM " << rom << " truth " << tf << " Hz; all of 3rd " << j["rom"]["3"]);
    REQUIRE(rom["freq_hz"].is_number());
    CHECK(std::abs(rom["freq_hz"].get<double>() - tf) <= 0.03 * tf);
  }
  // Two TIs: the lash's 95 % interval must hold the truth; the figure itself is withheld until
  // the interval is within stats.max_lash_ci95_rel (two values that disagree beyond their own
  // sigmas get t(1) = 12.7 on their scatter), and once given it is within 10 %.
  const json& rom3 = j["rom"]["3"];
  INFO("3rd: " << rom3.dump() << " truth lash " << truth["lash_deg"]);
  REQUIRE(rom3["lash_ci95_deg"].is_array());
  CHECK(rom3["lash_ci95_deg"][0].get<double>() <= truth["lash_deg"].get<double>());
  CHECK(rom3["lash_ci95_deg"][1].get<double>() >= truth["lash_deg"].get<double>());
  if (rom3["lash_status"] == "ok") {
    CHECK(std::abs(rom3["lash_deg"].get<double>() - truth["lash_deg"].get<double>()) <=
          0.10 * truth["lash_deg"].get<double>());
  } else {
    CHECK(rom3["lash_deg"].is_null());
  }
}

TEST_CASE("the 6-speed analysed with the pickup's ratios (what vehicle.yaml used to supply) rejects its events",
          "[analyze][cli][six_speed]") {
  const Recording& r = six_speed();
  const json j = analyze_six_speed(
      "six_speed_pickup", analyzer_yaml(true, "4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1, 0.854, 0.689, 0.636"));
  INFO(j["diagnostics"]["detector"]);
  CHECK(j["diagnostics"]["detector"]["rejected_ratio"].get<int>() > 0);
  CHECK(j["events"].size() < r.truth["events"].size());
}

TEST_CASE("analyze on the 6-speed without its final drive: exit 2 and file:line: vehicle.final_drive",
          "[analyze][cli][six_speed]") {
  const std::string cfg = write_temp("six_speed_no_fd.yaml", analyzer_yaml(false));
  const Run run = driveline("analyze --config " + cfg + " --log /dev/null");
  std::filesystem::remove(cfg);
  CHECK(run.exit_code == 2);
  INFO(run.err);
  CHECK(run.err.find(cfg + ":2: vehicle.final_drive: missing") != std::string::npos);
}

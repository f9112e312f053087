// test_rom_decode.cpp — `driveline rom decode` as a controller engineer runs it: frames written
// with the library into a candump log, one CRC byte corrupted and one counter jumped (CRC
// recomputed, so only the sequence check can catch it), foreign frames mixed in.
#include <catch2/catch.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "can/candump.hpp"
#include "can/dbc.hpp"
#include "can/e2e.hpp"
#include "rom/rom_frames.hpp"
#include "run_tool.hpp"

namespace {

const std::string rom_dbc_path = std::string(DRIVELINE_SOURCE_DIR) + "/dbc/drivelined_rom.dbc";

dl::rom::ShuffleParams shuffle(double f, double z, std::uint64_t n) {
  dl::rom::ShuffleParams p;
  p.valid = true;
  p.freq_hz = f;
  p.zeta = z;
  p.n = n;
  p.converged = true;
  p.freq_ci95_hz = {true, 0.99 * f, 1.01 * f};
  return p;
}

// Three rounds over gears 3..6: TI locked, TO open, lash, stiffness (12 frames per message).
std::vector<dl::can::CanFrame> rom_frames(const dl::rom::RomFramesConfig& cfg) {
  const auto parsed = dl::can::parse_dbc_file(rom_dbc_path);
  REQUIRE(parsed.ok());
  dl::rom::RomFrameEncoder enc(*parsed.database, cfg);
  std::vector<dl::can::CanFrame> out;
  std::int64_t t = 1'700'000'000'000'000'000;
  for (int round = 0; round < 3; ++round) {
    for (int g = 3; g <= 6; ++g) {
      dl::rom::LashParams l;
      l.valid = true;
      l.lash_deg = 17.0 - g;
      l.k_drive_nm_per_deg = 20.0 + g;
      l.k_coast_nm_per_deg = 18.0 + g;
      l.n = 5;
      dl::can::CanFrame f;
      const auto push = [&](bool ok) {
        REQUIRE(ok);
        f.timestamp_ns = (t += 10'000'000);
        out.push_back(f);
      };
      push(enc.encode_shuffle(dl::estimate::EventKind::tip_in, g, false, shuffle(0.6 * g + 1.6, 0.08, 6), true, f));
      push(enc.encode_shuffle(dl::estimate::EventKind::tip_out, g, true, shuffle(0.9 * g, 0.3, 4), true, f));
      push(enc.encode_lash(g, l, true, f));
      push(enc.encode_stiffness(g, l, true, f));
    }
  }
  return out;
}

std::string write_log(const std::string& name, const std::vector<dl::can::CanFrame>& frames) {
  const std::string path = run_tool::temp_path(name);
  dl::can::CandumpWriter w(path);
  for (const auto& f : frames) w.write(f, "can0");
  dl::can::CanFrame other;  // a vehicle frame the decoder must ignore and count
  other.id = 0x0C8;
  other.len = 8;
  w.write(other, "can0");
  w.write(other, "can0");
  w.close();
  return path;
}

}  // namespace

TEST_CASE("rom decode: clean frames decode, exit 0, table and counts printed") {
  const std::string log = write_log("rom_clean.log", rom_frames({}));
  const std::string json = run_tool::temp_path("rom_clean.json");
  const run_tool::Run r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " --log " + log + " --json " + json);
  INFO(r.out << r.err);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("DL_RomShuffleTi (0x6D0): 12 frames, 12 applied, 0 CRC errors, 0 sequence errors"));
  CHECK_THAT(r.out, Catch::Contains("other frames ignored: 2"));
  const auto j = nlohmann::json::parse(run_tool::read_file(json));
  CHECK(std::abs(j["gears"]["4"]["ti"]["freq_hz"].get<double>() - 4.0) < 0.0006);
  CHECK(std::abs(j["gears"]["4"]["to_open"]["freq_hz"].get<double>() - 3.6) < 0.0006);
  CHECK(std::abs(j["gears"]["5"]["lash"]["lash_deg"].get<double>() - 12.0) < 0.006);
  CHECK(j["gears"]["5"]["lash"]["ci95_rel_pct"].is_null());  // no interval: not available stays null
  CHECK(j["gears"]["1"]["ti"]["received"] == false);
  std::filesystem::remove(log);
  std::filesystem::remove(json);
}

TEST_CASE("rom decode: one corrupt CRC and one jumped counter are counted, exit 1") {
  std::vector<dl::can::CanFrame> frames = rom_frames({});
  frames[10].data[0] ^= 0x5A;             // a lash frame (round 0, gear 5: TI 8, TO 9, lash 10, stiffness 11)
  dl::can::CanFrame& stiff = frames[15];  // a stiffness frame: counter +6, CRC made right again
  stiff.data[1] = static_cast<std::uint8_t>((stiff.data[1] & 0xF0U) | (((stiff.data[1] & 0x0FU) + 6U) % 15U));
  stiff.data[0] = dl::can::e2e_crc(0x6D3, stiff.payload(), 0);
  const std::string log = write_log("rom_bad.log", frames);
  const run_tool::Run r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " " + log);
  INFO(r.out << r.err);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.out, Catch::Contains("DL_RomLash (0x6D2): 12 frames, 11 applied, 1 CRC errors, 0 sequence errors"));
  CHECK_THAT(r.out, Catch::Contains("DL_RomStiffness (0x6D3): 12 frames, 11 applied, 0 CRC errors, 1 sequence errors"));
  CHECK_THAT(r.out, Catch::Contains("DL_RomShuffleTi (0x6D0): 12 frames, 12 applied, 0 CRC errors, 0 sequence errors"));
  CHECK_THAT(r.err, Catch::Contains("1 frames failed their CRC"));
  std::filesystem::remove(log);
}

TEST_CASE("rom decode: remapped ids need --id, bad options exit 2") {
  dl::rom::RomFramesConfig cfg;
  cfg.ids = {{"DL_RomShuffleTi", 0x7A0, false}};
  const std::string log = write_log("rom_remap.log", rom_frames(cfg));
  run_tool::Run r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " " + log);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("DL_RomShuffleTi (0x6D0): 0 frames"));
  CHECK_THAT(r.out, Catch::Contains("other frames ignored: 14"));
  r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " --id DL_RomShuffleTi=0x7A0 " + log);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("DL_RomShuffleTi (0x7A0): 12 frames, 12 applied"));
  r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " --id DL_RomShuffleTi " + log);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("is not NAME=ID"));
  r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " --id DL_Nope=0x100 " + log);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("no message named 'DL_Nope'"));
  r = run_tool::driveline("rom decode --dbc " + rom_dbc_path + " --id DL_RomLash=0x20000000 " + log);
  CHECK(r.exit_code == 2);
  std::filesystem::remove(log);
}

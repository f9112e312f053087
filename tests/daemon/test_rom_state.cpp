// The state file's text (rom/rom_state.hpp): exact round trip, one test per failure class with
// its message, and any single flipped byte of a real file detected.
#include <catch2/catch.hpp>

#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rom/rom_state.hpp"

using dl::estimate::EventKind;
using dl::estimate::Lockup;
using dl::rom::RomEntry;
using dl::rom::StateError;

namespace {

const std::string fp = "gears=4.696,2.985,2.146,1.769,1.520,1.275,1.000,0.854,0.689,0.636;final_drive=3.55";

// Awkward doubles: random bit patterns (finite), subnormals, extremes, values with no short form.
std::vector<RomEntry> awkward_entries(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  const auto any_finite = [&] {
    for (;;) {
      const double d = std::bit_cast<double>(rng());
      if (std::isfinite(d)) return d;
    }
  };
  const std::vector<double> special{0.1,
                                    1.0 / 3.0,
                                    -0.0,
                                    std::numeric_limits<double>::denorm_min(),
                                    std::numeric_limits<double>::min(),
                                    std::numeric_limits<double>::max(),
                                    -std::numeric_limits<double>::max(),
                                    4.8399999999999999};
  std::vector<RomEntry> out;
  for (std::size_t i = 0; i < n; ++i) {
    const auto pick = [&] { return i < special.size() ? special[i] : any_finite(); };
    const int gear = 1 + static_cast<int>(i % dl::config::max_gears);
    if (i % 3 == 0)
      out.push_back(dl::rom::lash_entry(gear, pick(), pick(), pick(), pick()));
    else
      out.push_back(dl::rom::shuffle_entry(gear, i % 2 ? EventKind::tip_in : EventKind::tip_out,
                                           i % 5 ? Lockup::locked : Lockup::open, pick(), pick(), pick()));
  }
  return out;
}

bool same_bits(const RomEntry& a, const RomEntry& b) {
  const double xa[] = {a.freq_hz,           a.zeta, a.amplitude, a.lash_deg, a.sigma_deg, a.k_drive_nm_per_deg,
                       a.k_coast_nm_per_deg};
  const double xb[] = {b.freq_hz,           b.zeta, b.amplitude, b.lash_deg, b.sigma_deg, b.k_drive_nm_per_deg,
                       b.k_coast_nm_per_deg};
  return a.kind == b.kind && a.gear == b.gear && a.event == b.event && a.lockup == b.lockup &&
         std::memcmp(xa, xb, sizeof xa) == 0;
}

std::string real_file() { return dl::rom::format_rom_state({1700000000, fp}, awkward_entries(40, 11)); }

// Rewrites the checksum line so a deliberate content edit passes the CRC and reaches the field
// checks (the independent CRC is zlib's, the format's own choice).
std::string reseal(std::string body) {
  const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()));
  char line[32];
  std::snprintf(line, sizeof line, "crc32 %08lx\n", crc);
  return body + line;
}

std::string body_of(const std::string& file) { return file.substr(0, file.rfind("crc32 ")); }

dl::rom::RomStateParse parse(const std::string& text) { return dl::rom::parse_rom_state(text, "state.txt", fp); }

}  // namespace

TEST_CASE("rom state: format then parse gives back the header and every double bit for bit", "[rom][state]") {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const std::vector<RomEntry> in = awkward_entries(200, seed);
    const std::string text = dl::rom::format_rom_state({1700000000 + seed, fp}, in);
    const dl::rom::RomStateParse out = parse(text);
    REQUIRE(out.ok());
    CHECK(out.message.empty());
    CHECK(out.header.written_unix_s == 1700000000 + seed);
    CHECK(out.header.fingerprint == fp);
    REQUIRE(out.entries.size() == in.size());
    for (std::size_t i = 0; i < in.size(); ++i) REQUIRE(same_bits(out.entries[i], in[i]));
  }
}

TEST_CASE("rom state: the text is as documented, its CRC is zlib's over everything before it", "[rom][state]") {
  const std::vector<RomEntry> in{dl::rom::shuffle_entry(3, EventKind::tip_in, Lockup::locked, 4.84, 0.123, 35.5),
                                 dl::rom::lash_entry(3, 2.5, 0.41, 118.2, 86)};
  const std::string text = dl::rom::format_rom_state({1700000000, "v1"}, in);
  const std::string body =
      "drivelined-state 1\nwritten 1700000000 2023-11-14T22:13:20Z\nfingerprint v1\nentries 2\n"
      "shuffle 3 ti locked 4.84 0.123 35.5\nlash 3 2.5 0.41 118.2 86\n";
  CHECK(text == reseal(body));
  CHECK(dl::rom::format_rom_state({0, "v1"}, {}).find("written 0 1970-01-01T00:00:00Z\n") != std::string::npos);
  CHECK(dl::rom::utc_iso8601(951782400) == "2000-02-29T00:00:00Z");  // date -u -d @951782400
  CHECK(dl::rom::utc_iso8601(253402300799) == "9999-12-31T23:59:59Z");
}

TEST_CASE("rom state: every failure class names origin:line and what is wrong", "[rom][state]") {
  const std::string good = real_file();
  const std::string body = body_of(good);
  struct Case {
    std::string text;
    std::string expected_fp;
    StateError error;
    std::uint64_t line;
    std::string says;
  };
  const auto replace = [&](std::string s, const std::string& from, const std::string& to) {
    const std::size_t at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
  };
  const std::string entry_line =
      body.substr(body.find("\nshuffle ") + 1, body.find('\n', body.find("\nshuffle ") + 1) - body.find("\nshuffle "));
  const std::vector<Case> cases{
      {"", fp, StateError::bad_magic, 1, "not a drivelined state file"},
      {"gear: 3\nfoo\n", fp, StateError::bad_magic, 1, "not a drivelined state file"},
      {"drivelined-state x\n", fp, StateError::bad_magic, 1, "bad version number"},
      {replace(good, "drivelined-state 1", "drivelined-state 2"), fp, StateError::unsupported_version, 1,
       "version 2 is not supported (this build reads 1)"},
      {good.substr(0, good.size() - 1), fp, StateError::truncated, 45, "truncated"},
      {body, fp, StateError::truncated, 44, "truncated: no checksum line"},
      {good.substr(0, good.size() / 2), fp, StateError::truncated, 0, "truncated"},
      {replace(good, "written 1700000000", "written 1700000001"), fp, StateError::checksum_mismatch, 45,
       "checksum mismatch"},
      {replace(good, "crc32 ", "crc32 X"), fp, StateError::bad_field, 45, "bad checksum line"},
      {good, "another vehicle", StateError::fingerprint_mismatch, 3, "learned on another vehicle: fingerprint 'gears="},
      {reseal(replace(body, "written 1700000000 ", "written 1700000001 ")), fp, StateError::bad_field, 2,
       "bad 'written"},
      {reseal(replace(body, "fingerprint ", "fingerprint\t")), fp, StateError::bad_field, 3, "bad 'fingerprint"},
      {reseal(replace(body, "entries 40", "entries forty")), fp, StateError::bad_field, 4, "bad 'entries <count>'"},
      {reseal(replace(body, "entries 40", "entries 41")), fp, StateError::bad_field, 45,
       "the entries line says 41, the file holds 40"},
      {reseal(replace(body, entry_line, "shuffle 3 ti locked 4.8 0.1\n")), fp, StateError::bad_field, 0, "bad entry"},
      {reseal(replace(body, entry_line, "shuffle 3 tx locked 1 2 3\n")), fp, StateError::bad_field, 0,
       "bad field in shuffle entry"},
      {reseal(replace(body, entry_line, "shuffle 3 ti locked 1 2,5 3\n")), fp, StateError::bad_field, 0,
       "bad field in shuffle entry"},
      {reseal(replace(body, entry_line, "shuffle 11 ti locked 1 2 3\n")), fp, StateError::out_of_range, 0,
       "shuffle entry out of range (gear 1..10"},
      {reseal(replace(body, entry_line, "shuffle 0 ti locked 1 2 3\n")), fp, StateError::out_of_range, 0,
       "out of range"},
      {reseal(replace(body, entry_line, "shuffle 2 ti locked nan 2 3\n")), fp, StateError::out_of_range, 0,
       "out of range"},
  };
  for (const Case& c : cases) {
    INFO(c.text.substr(0, 200));
    const dl::rom::RomStateParse r = dl::rom::parse_rom_state(c.text, "state.txt", c.expected_fp);
    CHECK_FALSE(r.ok());
    CHECK(r.error == c.error);
    CHECK(r.entries.empty());
    if (c.line != 0) CHECK(r.line == c.line);
    CHECK(r.message.rfind("state.txt:" + std::to_string(r.line) + ": ", 0) == 0);
    INFO(r.message);
    CHECK(r.message.find(c.says) != std::string::npos);
  }
}

TEST_CASE("rom state: a bad entry's line number is the file's", "[rom][state]") {
  const std::string body = body_of(real_file());
  // Line 5 is the first entry: break the 10th entry (line 14).
  std::size_t at = 0;
  for (int i = 0; i < 13; ++i) at = body.find('\n', at) + 1;
  const std::size_t end = body.find('\n', at);
  std::string edited = body;
  edited.replace(at, end - at, "lash 2 1 2 3");
  const dl::rom::RomStateParse r = parse(reseal(edited));
  CHECK(r.error == StateError::bad_field);
  CHECK(r.line == 14);
}

TEST_CASE("rom state: a single flipped byte anywhere in a real file is always detected", "[rom][state]") {
  const std::string good = real_file();
  REQUIRE(parse(good).ok());
  std::size_t detected = 0;
  for (std::size_t pos = 0; pos < good.size(); ++pos) {
    for (const unsigned mask : {0x01U, 0x20U, 0x80U, 0xffU}) {
      std::string bad = good;
      bad[pos] = static_cast<char>(static_cast<unsigned char>(bad[pos]) ^ mask);
      const dl::rom::RomStateParse r = parse(bad);
      INFO("byte " << pos << " ^ " << int(mask));
      REQUIRE_FALSE(r.ok());
      REQUIRE(r.entries.empty());
      ++detected;
    }
  }
  CHECK(detected == 4 * good.size());
}

TEST_CASE("rom state: every truncation of a real file is detected", "[rom][state]") {
  const std::string good = real_file();
  for (std::size_t n = 0; n < good.size(); ++n) {
    INFO("first " << n << " bytes");
    REQUIRE_FALSE(parse(good.substr(0, n)).ok());
  }
}

TEST_CASE("rom state: format refuses what it could not read back", "[rom][state]") {
  const std::vector<RomEntry> none;
  CHECK_THROWS_AS(dl::rom::format_rom_state({0, ""}, none), std::invalid_argument);
  CHECK_THROWS_AS(dl::rom::format_rom_state({0, "a\nb"}, none), std::invalid_argument);
  CHECK_THROWS_AS(dl::rom::format_rom_state({-1, "a"}, none), std::invalid_argument);
  const std::vector<RomEntry> bad{dl::rom::lash_entry(12, 1, 1, 1, 1)};
  CHECK_THROWS_AS(dl::rom::format_rom_state({0, "a"}, bad), std::invalid_argument);
}

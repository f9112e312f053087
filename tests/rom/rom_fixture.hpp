// rom_fixture.hpp — the ROM DBC parsed once, and a snapshot with every gear and lock-up state
// filled with distinct plausible values (for the frame round trips and the gate tests).
#pragma once

#include <catch2/catch.hpp>

#include <string>

#include "can/dbc.hpp"
#include "rom/rom_store.hpp"

namespace rom_fixture {

inline const dl::can::Database& rom_dbc() {
  static const dl::can::DbcParseResult parsed =
      dl::can::parse_dbc_file(std::string(DRIVELINE_SOURCE_DIR) + "/dbc/drivelined_rom.dbc");
  REQUIRE(parsed.ok());
  return *parsed.database;
}

inline dl::rom::ShuffleParams shuffle(double freq_hz, double zeta, std::uint64_t n) {
  dl::rom::ShuffleParams p;
  p.valid = true;
  p.freq_hz = freq_hz;
  p.std_hz = 0.05 * freq_hz;
  p.zeta = zeta;
  p.zeta_std = 0.01;
  p.n = n;
  p.freq_ci95_hz = {true, freq_hz * 0.98, freq_hz * 1.02};
  p.converged = true;
  return p;
}

inline dl::rom::LashParams lash(double lash_deg, double k_drive, double k_coast, std::uint64_t n) {
  dl::rom::LashParams l;
  l.valid = true;
  l.lash_deg = lash_deg;
  l.lash_std_deg = 0.05 * lash_deg;
  l.lash_ci95_deg = {true, lash_deg * 0.97, lash_deg * 1.03};
  l.converged = true;
  l.birge_ratio = 1.35;
  l.k_drive_nm_per_deg = k_drive;
  l.k_coast_nm_per_deg = k_coast;
  l.n = n;
  return l;
}

// Gear g: TI 2 + 0.6 g Hz (open +1.3 Hz), TO 3 % lower, zeta 0.05 + 0.01 g (open x4), lash 16 - g deg.
inline dl::rom::RomSnapshot full_snapshot() {
  dl::rom::RomSnapshot s;
  for (int g = 1; g <= 10; ++g) {
    auto& gp = s.gear[static_cast<std::size_t>(g - 1)];
    const double f = 2.0 + 0.6137 * g;
    const double z = 0.05 + 0.0113 * g;
    gp.ti = shuffle(f, z, 5U + static_cast<unsigned>(g));
    gp.to = shuffle(0.97 * f, 0.9 * z, 4U + static_cast<unsigned>(g));
    gp.ti_open = shuffle(f + 1.3, 4.0 * z, 3U + static_cast<unsigned>(g));
    gp.to_open = shuffle(0.97 * f + 1.3, 3.5 * z, 3U + static_cast<unsigned>(g));
    gp.lash = lash(16.0 - g * 1.037, 18.0 + 3.3 * g, 15.5 + 2.9 * g, 6U + static_cast<unsigned>(g));
  }
  return s;
}

}  // namespace rom_fixture

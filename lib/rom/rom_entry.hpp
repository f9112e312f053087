// rom_entry.hpp — what one offer to the ROM store carried: the unit the state file persists.
//
// Design note. The store keeps incremental statistics (Welford, P² markers, a warm-up screen,
// bounded histories) whose bytes are an implementation detail; persisting them would tie the
// state file to every change of estimate/stats. What is stable is the store's input: one
// per-event shuffle or lash estimate per add. A RomEntry is exactly the arguments of one
// add_shuffle / add_lash call, so replaying a sequence of entries into a fresh store (same
// RobustStatsConfig) rebuilds the same store, whatever the statistics look like inside.
#pragma once

#include <cmath>
#include <cstdint>

#include "config/gears.hpp"
#include "estimate/stats.hpp"

namespace dl::rom {

enum class EntryKind : std::uint8_t { shuffle, lash };

struct RomEntry {
  EntryKind kind = EntryKind::shuffle;
  int gear = 0;  // 1..config::max_gears
  // shuffle only
  estimate::EventKind event = estimate::EventKind::tip_in;
  estimate::Lockup lockup = estimate::Lockup::locked;
  double freq_hz = 0.0;
  double zeta = 0.0;
  double amplitude = 0.0;
  // lash only
  double lash_deg = 0.0;
  double sigma_deg = 0.0;
  double k_drive_nm_per_deg = 0.0;
  double k_coast_nm_per_deg = 0.0;

  friend bool operator==(const RomEntry&, const RomEntry&) = default;
};

[[nodiscard]] inline RomEntry shuffle_entry(int gear, estimate::EventKind event, estimate::Lockup lockup,
                                            double freq_hz, double zeta, double amplitude) noexcept {
  RomEntry e;
  e.kind = EntryKind::shuffle;
  e.gear = gear;
  e.event = event;
  e.lockup = lockup;
  e.freq_hz = freq_hz;
  e.zeta = zeta;
  e.amplitude = amplitude;
  return e;
}

[[nodiscard]] inline RomEntry lash_entry(int gear, double lash_deg, double sigma_deg, double k_drive_nm_per_deg,
                                         double k_coast_nm_per_deg) noexcept {
  RomEntry e;
  e.kind = EntryKind::lash;
  e.gear = gear;
  e.lash_deg = lash_deg;
  e.sigma_deg = sigma_deg;
  e.k_drive_nm_per_deg = k_drive_nm_per_deg;
  e.k_coast_nm_per_deg = k_coast_nm_per_deg;
  return e;
}

// What a state file may hold: a gear the store has, known enumerators and finite numbers (the store ignores a
// non-finite value, so dropping one loses nothing but its count). The fields of the other kind
// are not looked at.
[[nodiscard]] inline bool persistable(const RomEntry& e) noexcept {
  if (e.gear < 1 || e.gear > config::max_gears || e.kind > EntryKind::lash) return false;
  if (e.kind == EntryKind::shuffle)
    return e.event <= estimate::EventKind::tip_out && e.lockup <= estimate::Lockup::open && std::isfinite(e.freq_hz) &&
           std::isfinite(e.zeta) && std::isfinite(e.amplitude);
  return std::isfinite(e.lash_deg) && std::isfinite(e.sigma_deg) && std::isfinite(e.k_drive_nm_per_deg) &&
         std::isfinite(e.k_coast_nm_per_deg);
}

}  // namespace dl::rom

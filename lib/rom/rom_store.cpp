#include "rom/rom_store.hpp"

namespace dl::rom {
namespace {

ShuffleParams shuffle_params(const estimate::ShuffleStatsSummary& s) noexcept {
  ShuffleParams p;
  p.n = s.freq_hz.n;
  p.valid = p.n > 0;
  p.freq_hz = s.freq_hz.median;
  p.mean_hz = s.freq_hz.mean;
  p.std_hz = s.freq_hz.std;
  p.zeta = s.zeta.median;
  p.zeta_std = s.zeta.std;
  p.rejected = s.freq_hz.rejected;
  return p;
}

}  // namespace

estimate::AddResult RomStore::add_shuffle(int gear, estimate::EventKind kind, double freq_hz, double zeta,
                                          double amplitude, estimate::Lockup lockup) noexcept {
  estimate::AddResult r = estimate::AddResult::rejected;
  if (!tables_.add_shuffle(gear, kind, freq_hz, zeta, amplitude, &r, lockup)) return estimate::AddResult::rejected;
  return r;
}

estimate::AddResult RomStore::add_lash(int gear, double lash_deg, double k_drive_nm_per_deg,
                                       double k_coast_nm_per_deg) noexcept {
  estimate::AddResult r = estimate::AddResult::rejected;
  if (!tables_.add_lash(gear, lash_deg, k_drive_nm_per_deg, k_coast_nm_per_deg, &r))
    return estimate::AddResult::rejected;
  return r;
}

RomSnapshot RomStore::snapshot() const noexcept {
  RomSnapshot out;
  for (int g = 1; g <= config::max_gears; ++g) {
    GearParams& p = out.gear[static_cast<std::size_t>(g - 1)];
    p.ti = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_in));
    p.to = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_out));
    p.ti_open = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_in, estimate::Lockup::open));
    p.to_open = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_out, estimate::Lockup::open));
    const estimate::LashStatsSummary l = tables_.lash(g);
    p.lash.n = l.lash_deg.n;
    p.lash.valid = p.lash.n > 0;
    p.lash.lash_deg = l.lash_deg.median;
    p.lash.lash_std_deg = l.lash_deg.std;
    p.lash.k_drive_nm_per_deg = l.k_drive_nm_per_deg.median;
    p.lash.k_coast_nm_per_deg = l.k_coast_nm_per_deg.median;
    p.lash.rejected = l.lash_deg.rejected;
  }
  return out;
}

}  // namespace dl::rom

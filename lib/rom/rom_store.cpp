#include "rom/rom_store.hpp"

#include <cmath>

namespace dl::rom {
namespace {

// Narrow enough, and holding the reported value: a gated median outside the interval of the
// screened history means the gate kept the wrong cluster (a warm-up screen on a bimodal start).
bool within(const estimate::Interval& i, double value, double max_rel) noexcept {
  return i.valid && std::isfinite(value) && i.half_width() <= max_rel * std::abs(value) && i.lo <= value &&
         value <= i.hi;
}

// The same with an absolute width: a lash near zero is converged on a narrow enough interval.
bool within_deg(const estimate::Interval& i, double value, double max_half_width) noexcept {
  return i.valid && std::isfinite(value) && i.half_width() <= max_half_width && i.lo <= value && value <= i.hi;
}

ShuffleParams shuffle_params(const estimate::ShuffleStatsSummary& s, double max_rel) noexcept {
  ShuffleParams p;
  p.n = s.freq_hz.n;
  p.valid = p.n > 0;
  p.freq_hz = s.freq_hz.median;
  p.mean_hz = s.freq_hz.mean;
  p.std_hz = s.freq_hz.std;
  p.zeta = s.zeta.median;
  p.zeta_std = s.zeta.std;
  p.rejected = s.freq_hz.rejected;
  p.freq_ci95_hz = s.freq_ci95_hz;
  p.zeta_ci95 = s.zeta_ci95;
  p.converged = within(p.freq_ci95_hz, p.freq_hz, max_rel);
  return p;
}

}  // namespace

estimate::AddResult RomStore::add_shuffle(int gear, estimate::EventKind kind, double freq_hz, double zeta,
                                          double amplitude, estimate::Lockup lockup) noexcept {
  estimate::AddResult r = estimate::AddResult::rejected;
  if (!tables_.add_shuffle(gear, kind, freq_hz, zeta, amplitude, &r, lockup)) return estimate::AddResult::rejected;
  return r;
}

estimate::AddResult RomStore::add_lash(int gear, double lash_deg, double sigma_deg, double k_drive_nm_per_deg,
                                       double k_coast_nm_per_deg) noexcept {
  estimate::AddResult r = estimate::AddResult::rejected;
  if (!tables_.add_lash(gear, lash_deg, sigma_deg, k_drive_nm_per_deg, k_coast_nm_per_deg, &r))
    return estimate::AddResult::rejected;
  return r;
}

estimate::AddResult RomStore::add(const RomEntry& e) noexcept {
  if (e.kind == EntryKind::shuffle) return add_shuffle(e.gear, e.event, e.freq_hz, e.zeta, e.amplitude, e.lockup);
  return add_lash(e.gear, e.lash_deg, e.sigma_deg, e.k_drive_nm_per_deg, e.k_coast_nm_per_deg);
}

RomSnapshot RomStore::snapshot() const noexcept {
  RomSnapshot out;
  for (int g = 1; g <= config::max_gears; ++g) {
    GearParams& p = out.gear[static_cast<std::size_t>(g - 1)];
    const double f = config_.max_freq_ci95_rel;
    p.ti = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_in), f);
    p.to = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_out), f);
    p.ti_open = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_in, estimate::Lockup::open), f);
    p.to_open = shuffle_params(tables_.shuffle(g, estimate::EventKind::tip_out, estimate::Lockup::open), f);
    const estimate::LashStatsSummary l = tables_.lash(g);
    p.lash.n = l.lash_deg.n;
    p.lash.valid = p.lash.n > 0;
    p.lash.lash_deg = l.lash_deg.mean;
    p.lash.lash_ci95_deg = l.lash_ci95_deg;
    p.lash.birge_ratio = l.birge_ratio;
    p.lash.converged = within(l.lash_ci95_deg, l.lash_deg.mean, config_.max_lash_ci95_rel) ||
                       within_deg(l.lash_ci95_deg, l.lash_deg.mean, config_.lash_ci95_floor_deg);
    p.lash.lash_std_deg = l.lash_deg.std;
    p.lash.k_drive_nm_per_deg = l.k_drive_nm_per_deg.median;
    p.lash.k_coast_nm_per_deg = l.k_coast_nm_per_deg.median;
    p.lash.rejected = l.lash_deg.rejected;
  }
  return out;
}

}  // namespace dl::rom

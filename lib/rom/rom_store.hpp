// rom_store.hpp — the per-gear reduced-order-model parameters the pipeline learns.
//
// Design note. The store is the estimators' incremental statistics (estimate::EstimateTables:
// shuffle per gear x {TI, TO}, lash per gear, Welford with 2-sigma rejection, no stored history)
// plus a snapshot() that turns them into plain numbers a publisher can encode and a report can
// print. The snapshot reports medians for frequency and damping (robust, and what the accuracy
// criteria are stated on) and the sample std of the accepted values; a field is `valid` only when
// at least one event was accepted. Values are TIS-plane: lash in degrees at the transmission
// input, stiffness in Nm (TIS-plane torque) per degree.
#pragma once

#include <array>
#include <cstdint>

#include "config/gears.hpp"
#include "estimate/stats.hpp"
#include "rom/rom_entry.hpp"

namespace dl::rom {

struct ShuffleParams {
  bool valid = false;
  double freq_hz = 0.0;  // median damped frequency of the accepted events
  double mean_hz = 0.0;
  double std_hz = 0.0;
  double zeta = 0.0;  // median damping ratio of the events accepted on frequency
  double zeta_std = 0.0;
  estimate::Interval freq_ci95_hz{};  // mean +- t s / sqrt(n); invalid below two events
  estimate::Interval zeta_ci95{};
  bool converged = false;  // freq_ci95_hz valid, half-width <= max_freq_ci95_rel * freq_hz, holds freq_hz
  std::uint64_t n = 0;
  std::uint64_t rejected = 0;  // 2-sigma outliers
};

struct LashParams {
  bool valid = false;
  double lash_deg = 0.0;  // inverse-variance weighted mean of the MAD-screened values
  double lash_std_deg = 0.0;
  estimate::Interval lash_ci95_deg{};
  bool converged = false;  // half-width <= max_lash_ci95_rel * lash_deg
  double birge_ratio = 0.0;
  double k_drive_nm_per_deg = 0.0;  // median
  double k_coast_nm_per_deg = 0.0;
  std::uint64_t n = 0;
  std::uint64_t rejected = 0;
};

struct GearParams {
  ShuffleParams ti;  // lock-up clutch locked during the decay (or no converter state known)
  ShuffleParams to;
  ShuffleParams ti_open;  // lock-up open or slipping: the engine decoupled, another mode
  ShuffleParams to_open;
  LashParams lash;
  [[nodiscard]] bool any() const noexcept {
    return ti.valid || to.valid || ti_open.valid || to_open.valid || lash.valid;
  }
};

struct RomSnapshot {
  std::array<GearParams, config::max_gears> gear{};  // gear[g - 1]
  [[nodiscard]] const GearParams& of(int g) const noexcept { return gear[static_cast<std::size_t>(g - 1)]; }
};

class RomStore {
 public:
  void configure(const estimate::RobustStatsConfig& config) noexcept {
    config_ = config;
    tables_.configure(config);
  }
  estimate::AddResult add_shuffle(int gear, estimate::EventKind kind, double freq_hz, double zeta, double amplitude,
                                  estimate::Lockup lockup = estimate::Lockup::locked) noexcept;
  estimate::AddResult add_lash(int gear, double lash_deg, double sigma_deg, double k_drive_nm_per_deg,
                               double k_coast_nm_per_deg) noexcept;
  // One offer as the state journal keeps it (rom_entry.hpp): the add of its kind.
  estimate::AddResult add(const RomEntry& e) noexcept;
  [[nodiscard]] RomSnapshot snapshot() const noexcept;
  [[nodiscard]] const estimate::EstimateTables& tables() const noexcept { return tables_; }

 private:
  estimate::RobustStatsConfig config_{};
  estimate::EstimateTables tables_{};
};

}  // namespace dl::rom

// locate.hpp — where a replay's mismatch sits: residual energy per channel x event class x band,
// and the analyzer's ROM figures on the recording against the same on the simulation.
//
// Design note. The explainer must say where the simulation departs from the recording before it
// says why (issue 10 step 2). The recording is cut into windows of one length (3.5 s): one per
// analyzer event (TI, TO, SB; 0.5 s before to 3 s after its trigger, overlapping windows each
// kept whole, so a sample between two close events counts in both), and the rest of the grid,
// outside every event window, in consecutive segments of that length classed `drive` or `coast`
// by the sign of the recorded prop torque's mean over the segment (no prop torque: unclassed,
// counted). Each window carries its gear and lock-up state (the event's, or the replay input's
// schedules at the segment's middle), so every cell exists pooled and split by gear and by gear
// x lock-up.
//
// Per window and channel: r = recorded - simulated where both are finite. A window with fewer
// than `min_finite_fraction` such pairs is skipped (counted per channel); the rare gaps of a kept
// window are set to the window's mean. Then, exactly as scipy.signal.periodogram(r, fs,
// window='hann', detrend='constant', scaling='spectrum') computes it: the mean removed, a periodic
// Hann taper w, P_k = c |FFT(w r)_k|^2 / (sum w)^2 for the one-sided bins f_k = k fs / n (c = 2
// except at DC and, n even, Nyquist). A band's energy is the sum of P_k over its bins, a bin
// belonging to the band with lo <= f_k < hi (`above` includes Nyquist):
//   slow < 0.8 Hz (the open-loop replay's speed drift), body 0.8-1.5, shuffle 2-8, pitch 9-13,
//   above 13 Hz..Nyquist; the gaps 1.5-2 and 8-9 Hz belong to no band.
// A window's energies are weighted by its length (all are 3.5 s unless the options differ), so
// sums over windows are energies, not averages. A cell's value is its residual band energy over
// the channel's recorded-signal energy (the same windows and processing, every bin), so channels
// of different units compare: "residual energy as a fraction of the channel's signal energy".
//
// Noise floor. The recording carries its sensors' noise and the replay's simulation none, so every
// cell holds some noise that is no mismatch (the seat accelerometer's broadband noise alone is
// ~1e-3 of its signal energy, ten times a 5 % stiffness asymmetry's mark on the speeds). Per
// channel and band the floor is the median residual energy of one drive/coast segment window
// (steady stretches: the least dynamics for the twin to get wrong); a cell's `excess` is its
// energy less floor x its windows, at least 0, over the same signal energy. Ranking and shares use
// the excess: a cell's share is its excess over the sum of every pooled cell's excess (pooled
// shares sum to 1; split shares are fractions of the same total). Without segments the floor is 0
// (ChannelEnergy::floor_windows says so). The drive/coast cells are the floor's own windows, so
// their excess shows only what differs between segments: a mismatch in steady driving alone
// shows in `value`, not in the ranking (stated, not hidden).
//
// The ROM comparison takes the analyzer's accepted estimates (shuffle frequency and damping,
// lash) on the recording's events and on the simulation's, per gear x type (TI, TO) x lock-up
// state and pooled over lock-up: medians, counts and (simulated - recorded) / recorded.
//
// Offline only: allocates freely, no clock, no threads. Bad input (no events, an all-NaN channel,
// an empty grid) gives fewer or no cells and a summary saying so, never an exception.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "detect/event.hpp"
#include "explain/replay.hpp"

namespace dl::explain {

enum class Band : std::uint8_t { slow, body, shuffle, pitch, above };
inline constexpr std::size_t band_count = 5;
struct BandEdges {
  double lo_hz;
  double hi_hz;  // exclusive; infinity for `above`
};
[[nodiscard]] BandEdges band_edges(Band b) noexcept;
[[nodiscard]] std::string_view band_name(Band b) noexcept;  // "slow", "body", "shuffle", "pitch", "above"

enum class EventClass : std::uint8_t { ti, to, sb, drive, coast };
inline constexpr std::size_t event_class_count = 5;
[[nodiscard]] std::string_view event_class_name(EventClass c) noexcept;      // "TI", "TO", "SB", "drive", "coast"
[[nodiscard]] std::string_view lockup_name(detect::LockupState s) noexcept;  // "unknown", "locked", "open"

// One window's band energies (the note's definition); `total` sums every one-sided bin. Fewer than
// two samples or a non-finite one: every figure NaN.
struct BandEnergy {
  std::array<double, band_count> band{};
  double total = 0.0;
};
[[nodiscard]] BandEnergy band_energy(std::span<const double> x, double rate_hz);

struct Cell {
  Trace channel = Trace::tis_rpm;
  EventClass event = EventClass::ti;
  Band band = Band::slow;
  int gear = 0;                               // 0: pooled over gears
  std::optional<detect::LockupState> lockup;  // empty: pooled over lock-up states
  double value = 0.0;                         // residual band energy / channel signal energy
  double excess = 0.0;                        // the same less the noise floor, >= 0
  double share = 0.0;                         // excess / sum of the pooled cells' excess
  std::size_t windows = 0;
  [[nodiscard]] bool pooled() const noexcept { return gear == 0 && !lockup; }
};

struct RomStat {
  double recorded = std::numeric_limits<double>::quiet_NaN();   // median over accepted estimates
  double simulated = std::numeric_limits<double>::quiet_NaN();  // the same on the simulation
  double rel_diff = std::numeric_limits<double>::quiet_NaN();   // (simulated - recorded) / |recorded|
  std::size_t recorded_count = 0;
  std::size_t simulated_count = 0;
};

struct RomCompare {
  detect::EventType type = detect::EventType::ti;  // TI or TO
  int gear = 0;
  std::optional<detect::LockupState> lockup;  // empty: pooled over lock-up states
  RomStat shuffle_hz, shuffle_zeta, lash_deg;
};

struct ChannelEnergy {
  double signal_energy = 0.0;                    // the normaliser: 0 when the channel had no kept window
  std::size_t windows = 0;                       // kept
  std::size_t skipped = 0;                       // too few finite pairs
  std::array<double, band_count> noise_floor{};  // residual energy per window (the note); 0: none
  std::size_t floor_windows = 0;                 // the segments it is the median of
};

struct LocateOptions {
  WindowSpec window{};               // event windows; their length is every window's
  double min_finite_fraction = 0.9;  // of a window's samples, else skipped
  double agree_rel = 0.005;          // the summary calls ROM figures within this "agreeing"
};

struct Location {
  std::vector<Cell> cells;  // pooled cells ranked by excess, then the split cells ranked
  std::vector<RomCompare> rom;
  std::array<ChannelEnergy, trace_count> channels{};
  std::size_t event_windows = 0;
  std::size_t segments = 0;            // drive and coast
  std::size_t unclassed_segments = 0;  // no finite prop torque: neither drive nor coast
  std::string summary;
  [[nodiscard]] bool empty() const noexcept { return cells.empty(); }
};

[[nodiscard]] Location locate(const Replay& replay, const LocateOptions& options = {});
// The ROM comparison alone (part of locate).
[[nodiscard]] std::vector<RomCompare> rom_compare(const Replay& replay);

// The form: [{"channel", "event", "band", "share"}, ...], the pooled cells ranked.
[[nodiscard]] nlohmann::ordered_json located_json(const Location& location);
// The rest: the pooled cells again with their value, excess and windows, the split cells (with
// gear and lock-up too), per-channel energies and counts, the summary.
[[nodiscard]] nlohmann::ordered_json located_detail_json(const Location& location);
// [{"type", "gear", "lockup", "shuffle_hz": {...}, "shuffle_zeta": {...}, "lash_deg": {...}}, ...]
[[nodiscard]] nlohmann::ordered_json rom_compare_json(const std::vector<RomCompare>& rom);

}  // namespace dl::explain

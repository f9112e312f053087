// publish_gate.hpp — what of the ROM goes onto the bus, and when.
//
// Design note. Pure logic: the caller passes the snapshot and the time (int64 ns, one monotonic
// base); the gate says which items to send now. An item is one (gear, TI|TO, locked|open)
// shuffle page, or one gear's lash (its lash and stiffness frames: two frames). It is
// publishable only when plausible (PublishGateConfig: frequency, damping and lash ranges,
// minimum events, relative std, relative 95 % half-width, converged) and every figure is
// finite; otherwise it is withheld and withheld(item) says why, with the value and the limit,
// so the daemon can log "gear 4 TI withheld: n 2 < 3". A publishable item is sent when a figure
// moved by more than step_rel of what was last sent, or refresh_s after its last send. An item
// that was published and turns implausible is sent once more with available = false, so the
// controller hears it is withdrawn (frames with every value not available).
//
// Rate limit: at most max_frames_per_s frames in any 1 s window (a sliding window over the send
// times, exact, not a token bucket's average). Items that are due but do not fit stay due and are
// served first, oldest first, by the next calls: deferred, counted, never lost; a newer snapshot
// only refreshes what they will carry. configure() sizes everything; update() allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "config/gears.hpp"
#include "rom/rom_store.hpp"

namespace dl::rom {

struct PublishGateConfig {
  double min_freq_hz = 1.0;   // Hz, lowest plausible shuffle frequency
  double max_freq_hz = 15.0;  // Hz, highest
  double min_zeta = 0.0;      // damping ratio, lowest plausible
  double max_zeta = 1.0;      // highest (above 1 there is no oscillation to damp)
  double min_lash_deg = 0.0;  // deg at the TIS plane
  double max_lash_deg = 45.0;
  std::uint64_t min_events = 3;         // accepted events behind a figure
  double max_std_rel = 0.3;             // sample std / value (1): the dissertation's road scatter is ~0.25
  double max_ci95_rel = 0.1;            // 95 % interval half-width / value (1), where the snapshot has one
  bool require_converged = true;        // the snapshot's own convergence flag must be set
  double step_rel = 0.01;               // relative change of a figure vs the last sent one that triggers a send
  double refresh_s = 1.0;               // s, an unchanged item is re-sent this long after its last send
  std::uint32_t max_frames_per_s = 20;  // frames in any 1 s window, >= 2 (a lash item is two frames)
};

enum class ItemKind : std::uint8_t { ti, to, lash };

struct GateItem {
  int gear = 1;
  ItemKind kind = ItemKind::ti;
  bool open = false;  // lock-up open; always false for lash
  friend bool operator==(const GateItem&, const GateItem&) = default;
};

enum class Withheld : std::uint8_t {
  none,               // publishable
  no_estimate,        // no accepted event yet
  not_finite,         // a figure is NaN or infinite
  freq_out_of_range,  // outside [min_freq_hz, max_freq_hz]
  zeta_out_of_range,  // outside [min_zeta, max_zeta]
  lash_out_of_range,  // outside [min_lash_deg, max_lash_deg]
  too_few_events,     // n < min_events
  std_too_large,      // std / value > max_std_rel
  ci95_too_wide,      // half-width / value > max_ci95_rel
  not_converged,      // require_converged and the snapshot says not converged
};
[[nodiscard]] const char* to_string(Withheld w) noexcept;

struct WithholdDetail {
  Withheld reason = Withheld::no_estimate;
  double value = 0.0;  // the figure that failed (n, Hz, ratio, ...)
  double limit = 0.0;  // the limit it failed (the nearer bound for a range)
};

struct PublishItem {
  GateItem item;
  bool available = true;  // false: a withdrawal, send the item's frames as not available
};

class PublishGate {
 public:
  static constexpr std::size_t slots_per_gear = 5;  // TI locked/open, TO locked/open, lash
  static constexpr std::size_t item_count = config::max_gears * slots_per_gear;

  PublishGate() { configure({}); }
  // Throws std::invalid_argument naming the field and its value when a setting is unusable.
  void configure(const PublishGateConfig& config);

  // Items to send now (at most out.size()); returns how many were written. The caller sends each
  // item's frames (frames_of) from the snapshot it passed.
  std::size_t update(const RomSnapshot& snapshot, std::int64_t now_ns, std::span<PublishItem> out) noexcept;

  [[nodiscard]] const WithholdDetail& withheld(const GateItem& item) const noexcept;
  // "gear 4 TI withheld: n 2 < 3"
  [[nodiscard]] static std::string describe(const GateItem& item, const WithholdDetail& detail);
  [[nodiscard]] static std::size_t frames_of(const GateItem& item) noexcept {
    return item.kind == ItemKind::lash ? 2 : 1;
  }
  [[nodiscard]] static GateItem item_at(std::size_t slot) noexcept;
  [[nodiscard]] static std::size_t slot_of(const GateItem& item) noexcept;  // item_at's inverse

  [[nodiscard]] std::size_t pending() const noexcept;                                // due, waiting for the rate limit
  [[nodiscard]] std::uint64_t deferred_count() const noexcept { return deferred_; }  // deferrals so far
  [[nodiscard]] std::uint64_t frames_sent() const noexcept { return frames_sent_; }
  [[nodiscard]] const PublishGateConfig& config() const noexcept { return config_; }

 private:
  struct ItemState {
    WithholdDetail detail{};
    bool due = false;
    bool due_available = true;
    std::int64_t due_since_ns = 0;
    bool ever_sent = false;
    bool sent_available = false;
    std::int64_t last_sent_ns = 0;
    std::array<double, 3> sent{};  // the figures last sent (freq, zeta | lash, k_drive, k_coast)
  };

  [[nodiscard]] WithholdDetail check(const RomSnapshot& s, const GateItem& item) const noexcept;
  [[nodiscard]] bool changed(const ItemState& st, const std::array<double, 3>& now) const noexcept;
  void mark_due(const RomSnapshot& s, std::size_t slot, std::int64_t now_ns) noexcept;
  [[nodiscard]] std::size_t window_free(std::int64_t now_ns) noexcept;
  void record_sends(std::size_t frames, std::int64_t now_ns) noexcept;

  PublishGateConfig config_{};
  std::array<ItemState, item_count> items_{};
  std::vector<std::int64_t> send_ring_;  // send times of the last max_frames_per_s frames
  std::size_t ring_head_ = 0;            // oldest entry
  std::size_t ring_size_ = 0;
  std::uint64_t deferred_ = 0;
  std::uint64_t frames_sent_ = 0;
};

}  // namespace dl::rom

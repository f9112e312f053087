// publish_gate.cpp — plausibility, change/refresh and the sliding-window rate limit.
#include "rom/publish_gate.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace dl::rom {
namespace {

constexpr std::int64_t ns_per_s = 1'000'000'000;

const ShuffleParams& shuffle_of(const GearParams& g, const GateItem& item) noexcept {
  if (item.kind == ItemKind::ti) return item.open ? g.ti_open : g.ti;
  return item.open ? g.to_open : g.to;
}

std::array<double, 3> figures(const RomSnapshot& s, const GateItem& item) noexcept {
  const GearParams& g = s.of(item.gear);
  if (item.kind == ItemKind::lash) return {g.lash.lash_deg, g.lash.k_drive_nm_per_deg, g.lash.k_coast_nm_per_deg};
  const ShuffleParams& p = shuffle_of(g, item);
  return {p.freq_hz, p.zeta, 0.0};
}

bool finite_all(std::initializer_list<double> v) noexcept {
  for (const double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

WithholdDetail range_fail(Withheld w, double value, double lo, double hi) noexcept {
  return {w, value, value < lo ? lo : hi};
}

}  // namespace

const char* to_string(Withheld w) noexcept {
  switch (w) {
    case Withheld::none:
      return "none";
    case Withheld::no_estimate:
      return "no_estimate";
    case Withheld::not_finite:
      return "not_finite";
    case Withheld::freq_out_of_range:
      return "freq_out_of_range";
    case Withheld::zeta_out_of_range:
      return "zeta_out_of_range";
    case Withheld::lash_out_of_range:
      return "lash_out_of_range";
    case Withheld::too_few_events:
      return "too_few_events";
    case Withheld::std_too_large:
      return "std_too_large";
    case Withheld::ci95_too_wide:
      return "ci95_too_wide";
    case Withheld::not_converged:
      return "not_converged";
  }
  return "?";
}

void PublishGate::configure(const PublishGateConfig& c) {
  const auto bad = [](const char* field, double v, const char* why) {
    throw std::invalid_argument(fmt::format("publish gate: {} = {} {}", field, v, why));
  };
  if (!finite_all({c.min_freq_hz, c.max_freq_hz, c.min_zeta, c.max_zeta, c.min_lash_deg, c.max_lash_deg, c.max_std_rel,
                   c.max_ci95_rel, c.step_rel, c.refresh_s}))
    throw std::invalid_argument("publish gate: every setting must be finite");
  if (!(c.min_freq_hz > 0.0 && c.min_freq_hz < c.max_freq_hz))
    bad("min_freq_hz", c.min_freq_hz, "must be in (0, max_freq_hz)");
  if (!(c.min_zeta >= 0.0 && c.min_zeta < c.max_zeta)) bad("min_zeta", c.min_zeta, "must be in [0, max_zeta)");
  if (!(c.min_lash_deg >= 0.0 && c.min_lash_deg < c.max_lash_deg))
    bad("min_lash_deg", c.min_lash_deg, "must be in [0, max_lash_deg)");
  if (c.max_std_rel <= 0.0) bad("max_std_rel", c.max_std_rel, "must be > 0");
  if (c.max_ci95_rel <= 0.0) bad("max_ci95_rel", c.max_ci95_rel, "must be > 0");
  if (c.step_rel < 0.0) bad("step_rel", c.step_rel, "must be >= 0");
  if (c.refresh_s <= 0.0) bad("refresh_s", c.refresh_s, "must be > 0");
  if (c.max_frames_per_s < 2) bad("max_frames_per_s", c.max_frames_per_s, "must be >= 2 (a lash item is two frames)");
  config_ = c;
  items_ = {};
  send_ring_.assign(c.max_frames_per_s, 0);
  ring_head_ = ring_size_ = 0;
  deferred_ = frames_sent_ = 0;
}

GateItem PublishGate::item_at(std::size_t slot) noexcept {
  const int gear = static_cast<int>(slot / slots_per_gear) + 1;
  const std::size_t k = slot % slots_per_gear;
  if (k == 4) return {gear, ItemKind::lash, false};
  return {gear, k < 2 ? ItemKind::ti : ItemKind::to, (k & 1U) != 0};
}

std::size_t PublishGate::slot_of(const GateItem& item) noexcept {
  const auto g = static_cast<std::size_t>(item.gear - 1) * slots_per_gear;
  if (item.kind == ItemKind::lash) return g + 4;
  return g + (item.kind == ItemKind::ti ? 0U : 2U) + (item.open ? 1U : 0U);
}

const WithholdDetail& PublishGate::withheld(const GateItem& item) const noexcept {
  static const WithholdDetail none_such{Withheld::no_estimate, 0.0, 0.0};
  if (item.gear < 1 || item.gear > static_cast<int>(config::max_gears)) return none_such;
  return items_[slot_of(item)].detail;
}

WithholdDetail PublishGate::check(const RomSnapshot& s, const GateItem& item) const noexcept {
  const PublishGateConfig& c = config_;
  const auto n = [&](std::uint64_t events) {
    return WithholdDetail{Withheld::too_few_events, static_cast<double>(events), static_cast<double>(c.min_events)};
  };
  if (item.kind == ItemKind::lash) {
    const LashParams& l = s.of(item.gear).lash;
    if (!l.valid) return {Withheld::no_estimate, 0.0, 0.0};
    if (!finite_all({l.lash_deg, l.lash_std_deg})) return {Withheld::not_finite, l.lash_deg, 0.0};
    if (l.lash_deg < c.min_lash_deg || l.lash_deg > c.max_lash_deg)
      return range_fail(Withheld::lash_out_of_range, l.lash_deg, c.min_lash_deg, c.max_lash_deg);
    if (l.n < c.min_events) return n(l.n);
    if (l.lash_std_deg > c.max_std_rel * l.lash_deg)
      return {Withheld::std_too_large, l.lash_std_deg / l.lash_deg, c.max_std_rel};
    const double hw = l.lash_ci95_deg.half_width();
    if (l.lash_ci95_deg.valid && !(hw <= c.max_ci95_rel * l.lash_deg))
      return {Withheld::ci95_too_wide, hw / l.lash_deg, c.max_ci95_rel};
    if (c.require_converged && !l.converged) return {Withheld::not_converged, 0.0, 1.0};
    return {Withheld::none, 0.0, 0.0};
  }
  const ShuffleParams& p = shuffle_of(s.of(item.gear), item);
  if (!p.valid) return {Withheld::no_estimate, 0.0, 0.0};
  if (!finite_all({p.freq_hz, p.zeta, p.std_hz})) return {Withheld::not_finite, p.freq_hz, 0.0};
  if (p.freq_hz < c.min_freq_hz || p.freq_hz > c.max_freq_hz)
    return range_fail(Withheld::freq_out_of_range, p.freq_hz, c.min_freq_hz, c.max_freq_hz);
  if (p.zeta < c.min_zeta || p.zeta > c.max_zeta)
    return range_fail(Withheld::zeta_out_of_range, p.zeta, c.min_zeta, c.max_zeta);
  if (p.n < c.min_events) return n(p.n);
  if (p.std_hz > c.max_std_rel * p.freq_hz) return {Withheld::std_too_large, p.std_hz / p.freq_hz, c.max_std_rel};
  const double hw = p.freq_ci95_hz.half_width();
  if (p.freq_ci95_hz.valid && !(hw <= c.max_ci95_rel * p.freq_hz))
    return {Withheld::ci95_too_wide, hw / p.freq_hz, c.max_ci95_rel};
  if (c.require_converged && !p.converged) return {Withheld::not_converged, 0.0, 1.0};
  return {Withheld::none, 0.0, 0.0};
}

bool PublishGate::changed(const ItemState& st, const std::array<double, 3>& now) const noexcept {
  for (std::size_t i = 0; i < now.size(); ++i) {
    if (std::abs(now[i] - st.sent[i]) > config_.step_rel * std::abs(st.sent[i])) return true;
  }
  return false;
}

void PublishGate::mark_due(const RomSnapshot& s, std::size_t slot, std::int64_t now_ns) noexcept {
  ItemState& st = items_[slot];
  const GateItem item = item_at(slot);
  st.detail = check(s, item);
  const bool ok = st.detail.reason == Withheld::none;
  const auto refresh_ns = static_cast<std::int64_t>(config_.refresh_s * 1e9);
  bool send = false;
  if (ok) {
    send = !st.sent_available || changed(st, figures(s, item)) || now_ns - st.last_sent_ns >= refresh_ns;
  } else {
    send = st.sent_available;  // a withdrawal, once
  }
  if (send && !st.due) {
    st.due = true;
    st.due_since_ns = now_ns;
  }
  if (st.due) st.due_available = ok;
  if (!ok && !st.sent_available && st.due && !st.due_available) st.due = false;  // nothing to withdraw
}

std::size_t PublishGate::window_free(std::int64_t now_ns) noexcept {
  while (ring_size_ > 0 && now_ns - send_ring_[ring_head_] >= ns_per_s) {
    ring_head_ = (ring_head_ + 1) % send_ring_.size();
    --ring_size_;
  }
  return send_ring_.size() - ring_size_;
}

void PublishGate::record_sends(std::size_t frames, std::int64_t now_ns) noexcept {
  for (std::size_t i = 0; i < frames; ++i) {
    send_ring_[(ring_head_ + ring_size_) % send_ring_.size()] = now_ns;
    ++ring_size_;
  }
  frames_sent_ += frames;
}

std::size_t PublishGate::update(const RomSnapshot& snapshot, std::int64_t now_ns, std::span<PublishItem> out) noexcept {
  for (std::size_t slot = 0; slot < item_count; ++slot) mark_due(snapshot, slot, now_ns);
  std::size_t written = 0;
  std::size_t free = window_free(now_ns);
  // Oldest due first: repeated passes pick the earliest due_since among those left.
  for (;;) {
    std::size_t best = item_count;
    for (std::size_t slot = 0; slot < item_count; ++slot) {
      if (items_[slot].due && (best == item_count || items_[slot].due_since_ns < items_[best].due_since_ns))
        best = slot;
    }
    if (best == item_count) break;
    const GateItem item = item_at(best);
    const std::size_t cost = frames_of(item);
    if (written == out.size() || cost > free) break;
    ItemState& st = items_[best];
    out[written++] = {item, st.due_available};
    st.due = false;
    st.ever_sent = true;
    st.sent_available = st.due_available;
    st.last_sent_ns = now_ns;
    st.sent = figures(snapshot, item);
    record_sends(cost, now_ns);
    free -= cost;
  }
  deferred_ += pending();
  return written;
}

std::size_t PublishGate::pending() const noexcept {
  std::size_t n = 0;
  for (const ItemState& st : items_) n += st.due ? 1U : 0U;
  return n;
}

std::string PublishGate::describe(const GateItem& item, const WithholdDetail& d) {
  const char* kind = item.kind == ItemKind::lash ? "lash" : (item.kind == ItemKind::ti ? "TI" : "TO");
  const std::string what = fmt::format("gear {} {}{}", item.gear, kind, item.open ? " open" : "");
  switch (d.reason) {
    case Withheld::none:
      return what + " publishable";
    case Withheld::no_estimate:
      return what + " withheld: no estimate";
    case Withheld::not_finite:
      return what + " withheld: not finite";
    case Withheld::freq_out_of_range:
      return fmt::format("{} withheld: freq {:.3f} Hz beyond {} Hz", what, d.value, d.limit);
    case Withheld::zeta_out_of_range:
      return fmt::format("{} withheld: zeta {:.3f} beyond {}", what, d.value, d.limit);
    case Withheld::lash_out_of_range:
      return fmt::format("{} withheld: lash {:.2f} deg beyond {} deg", what, d.value, d.limit);
    case Withheld::too_few_events:
      return fmt::format("{} withheld: n {} < {}", what, d.value, d.limit);
    case Withheld::std_too_large:
      return fmt::format("{} withheld: std/value {:.3f} > {}", what, d.value, d.limit);
    case Withheld::ci95_too_wide:
      return fmt::format("{} withheld: ci95 half-width/value {:.3f} > {}", what, d.value, d.limit);
    case Withheld::not_converged:
      return what + " withheld: not converged";
  }
  return what;
}

}  // namespace dl::rom

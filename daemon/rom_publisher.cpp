// rom_publisher.cpp — see rom_publisher.hpp for the design note.
#include "daemon/rom_publisher.hpp"

#include <cmath>

#include <spdlog/spdlog.h>

namespace dl::daemon {
namespace {

const rom::ShuffleParams& shuffle_of(const rom::GearParams& g, const rom::GateItem& item) noexcept {
  if (item.kind == rom::ItemKind::ti) return item.open ? g.ti_open : g.ti;
  return item.open ? g.to_open : g.to;
}

rom::DrivabilityType type_of(detect::EventType t) noexcept {
  switch (t) {
    case detect::EventType::to:
      return rom::DrivabilityType::to;
    case detect::EventType::sb:
      return rom::DrivabilityType::sb;
    case detect::EventType::ti:
      break;
  }
  return rom::DrivabilityType::ti;
}

}  // namespace

rom::RomFramesConfig frames_config(const PublishSettings& settings) {
  rom::RomFramesConfig c;
  for (const auto& [name, id] : settings.ids) c.ids.push_back({name, id, id > can::max_standard_id});
  for (const auto& [name, id] : settings.data_ids) c.data_ids.push_back({name, id});
  return c;
}

RomPublisher::RomPublisher(const PublishSettings& settings, FrameOutput& output)
    : output_(output), events_(settings.events), encoder_(settings.dbc, frames_config(settings)) {
  gate_.configure(settings.gate);
  last_reason_.fill(rom::Withheld::none);
}

void RomPublisher::reconfigure(const rom::PublishGateConfig& gate) { gate_.configure(gate); }

void RomPublisher::push(can::CanFrame& f, std::int64_t now_ns) noexcept {
  f.timestamp_ns = now_ns;
  if (!output_.push(f)) ++stats_.output_drops;
}

void RomPublisher::send(const rom::PublishItem& p, const rom::RomSnapshot& rom, std::int64_t now_ns) noexcept {
  const rom::GearParams& g = rom.of(p.item.gear);
  can::CanFrame f;
  if (p.item.kind == rom::ItemKind::lash) {
    if (encoder_.encode_lash(p.item.gear, g.lash, p.available, f)) push(f, now_ns), ++stats_.rom_frames;
    if (encoder_.encode_stiffness(p.item.gear, g.lash, p.available, f)) push(f, now_ns), ++stats_.rom_frames;
  } else {
    const auto kind = p.item.kind == rom::ItemKind::ti ? estimate::EventKind::tip_in : estimate::EventKind::tip_out;
    if (encoder_.encode_shuffle(kind, p.item.gear, p.item.open, shuffle_of(g, p.item), p.available, f))
      push(f, now_ns), ++stats_.rom_frames;
  }
  const char* kind = p.item.kind == rom::ItemKind::lash ? "lash" : (p.item.kind == rom::ItemKind::ti ? "TI" : "TO");
  const char* state = p.item.open ? " open" : "";
  if (!p.available) {
    ++stats_.withdrawals;
    spdlog::warn("publish gear {} {}{}: withdrawn ({})", p.item.gear, kind, state,
                 rom::to_string(gate_.withheld(p.item).reason));
    return;
  }
  ++stats_.items_published;
  // A refresh of unchanged figures is a debug line; a change is worth an engineer's eye.
  const std::size_t slot = rom::PublishGate::slot_of(p.item);
  const std::array<double, 3> now =
      p.item.kind == rom::ItemKind::lash
          ? std::array<double, 3>{g.lash.lash_deg, g.lash.k_drive_nm_per_deg, static_cast<double>(g.lash.n)}
          : std::array<double, 3>{shuffle_of(g, p.item).freq_hz, shuffle_of(g, p.item).zeta,
                                  static_cast<double>(shuffle_of(g, p.item).n)};
  const auto level = now == logged_[slot] ? spdlog::level::debug : spdlog::level::info;
  logged_[slot] = now;
  if (p.item.kind == rom::ItemKind::lash) {
    spdlog::log(level, "publish gear {} lash {:.2f} deg [{:.2f}, {:.2f}] n {}, k drive/coast {:.1f}/{:.1f} Nm/deg",
                p.item.gear, g.lash.lash_deg, g.lash.lash_ci95_deg.lo, g.lash.lash_ci95_deg.hi, g.lash.n,
                g.lash.k_drive_nm_per_deg, g.lash.k_coast_nm_per_deg);
  } else {
    const rom::ShuffleParams& s = shuffle_of(g, p.item);
    spdlog::log(level, "publish gear {} {}{} {:.3f} Hz [{:.3f}, {:.3f}] zeta {:.3f} n {}", p.item.gear, kind, state,
                s.freq_hz, s.freq_ci95_hz.lo, s.freq_ci95_hz.hi, s.zeta, s.n);
  }
}

// A withheld reason is told when it changes (and only for items that have an estimate at all).
void RomPublisher::log_reasons() noexcept {
  for (std::size_t slot = 0; slot < rom::PublishGate::item_count; ++slot) {
    const rom::GateItem item = rom::PublishGate::item_at(slot);
    const rom::WithholdDetail& d = gate_.withheld(item);
    if (d.reason == last_reason_[slot] && reason_logged_[slot]) continue;
    last_reason_[slot] = d.reason;
    reason_logged_[slot] = true;
    if (d.reason == rom::Withheld::none || d.reason == rom::Withheld::no_estimate) continue;
    // Not PublishGate::describe (a std::string): this runs on the processing thread.
    spdlog::info("gear {} {}{} withheld: {} ({} vs limit {})", item.gear,
                 item.kind == rom::ItemKind::lash ? "lash" : (item.kind == rom::ItemKind::ti ? "TI" : "TO"),
                 item.open ? " open" : "", rom::to_string(d.reason), d.value, d.limit);
  }
}

void RomPublisher::tick(const rom::RomSnapshot& rom, std::int64_t now_ns) noexcept {
  const std::size_t n = gate_.update(rom, now_ns, due_);
  for (std::size_t i = 0; i < n; ++i) send(due_[i], rom, now_ns);
  log_reasons();
}

void RomPublisher::event(const pipeline::EventResult& r, std::int64_t now_ns) noexcept {
  if (!events_) return;
  rom::DrivabilityRecord d;
  d.type = type_of(r.event.type);
  d.gear = r.event.gear;
  if (r.vdv_valid) {
    d.vdv = r.vdv;
    d.twvdv = r.twvdv;
  }
  if (r.event.pp_seat_g.valid) d.seat_accel_pp_g = r.event.pp_seat_g.value;
  d.lash_crossings = r.event.lash_crossings;
  can::CanFrame f;
  if (encoder_.encode_drivability(d, f)) {
    push(f, now_ns);
    ++stats_.event_frames;
  }
}

}  // namespace dl::daemon

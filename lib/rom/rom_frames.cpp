// rom_frames.cpp — binding the ROM DBC, encoding pages, decoding them into a RomTable.
#include "rom/rom_frames.hpp"

#include <cmath>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

namespace dl::rom {
namespace {

// Field order per message; index 0 is the CRC, 1 the counter, 2 the page (or type) signal.
enum Field : std::size_t { f_crc, f_counter, f_page, f_a, f_b, f_c, f_d, f_e };

struct MessageSpec {
  const char* name;
  const char* prefix;
  std::array<const char*, 8> fields;  // nullptr: unused
};
constexpr std::array<MessageSpec, rom_message_count> specs{{
    {"DL_RomShuffleTi", "Ti", {"Crc", "Counter", "Page", "Freq", "Zeta", "Events", "FreqCi95Rel", "Converged"}},
    {"DL_RomShuffleTo", "To", {"Crc", "Counter", "Page", "Freq", "Zeta", "Events", "FreqCi95Rel", "Converged"}},
    {"DL_RomLash", "Lash", {"Crc", "Counter", "Gear", "Angle", "Events", "Ci95Rel", "Converged", "BirgeRatio"}},
    {"DL_RomStiffness", "Stiff", {"Crc", "Counter", "Gear", "Drive", "Coast", "Events", nullptr, nullptr}},
    {"DL_RomDrivability", "Drv", {"Crc", "Counter", "Type", "Gear", "Vdv", "Twvdv", "SeatAccelPp", "LashCrossings"}},
}};

constexpr std::uint64_t max_count = 1022;  // events fields: 10 bits, 1023 = not available

std::uint64_t all_ones(const can::SignalLayout& l) noexcept {
  return l.length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << l.length) - 1U;
}

// The CRC must be a whole Intel byte, the counter an Intel nibble: e2e.hpp works on bytes.
can::E2eLayout e2e_layout(const can::MessageCodec& m, std::int32_t crc, std::int32_t counter) {
  const can::SignalLayout& c = m.layout(static_cast<std::size_t>(crc));
  const can::SignalLayout& n = m.layout(static_cast<std::size_t>(counter));
  const bool crc_ok = c.byte_order == can::ByteOrder::little_endian && c.length == 8 && c.start_bit % 8 == 0;
  const bool counter_ok = n.byte_order == can::ByteOrder::little_endian && n.length == 4 && n.start_bit % 4 == 0;
  if (!crc_ok || !counter_ok || m.length() != 8 || m.is_fd())
    throw std::invalid_argument(
        fmt::format("ROM DBC message '{}': the CRC must be a whole byte and the counter a "
                    "nibble (Intel), in an 8-byte classic frame",
                    m.name()));
  return {static_cast<std::uint8_t>(c.start_bit / 8), static_cast<std::uint8_t>(n.start_bit / 8), n.start_bit % 8 == 4};
}

RomBinding bind_message(const can::Codec& codec, const MessageSpec& spec) {
  RomBinding b;
  b.codec = codec.find(spec.name);
  if (b.codec == nullptr) throw std::invalid_argument(fmt::format("ROM DBC: no message '{}'", spec.name));
  for (std::size_t i = 0; i < spec.fields.size(); ++i) {
    b.signal[i] = -1;
    if (spec.fields[i] == nullptr) continue;
    const std::string name = std::string(spec.prefix) + spec.fields[i];
    b.signal[i] = b.codec->signal_index(name);
    if (b.signal[i] < 0)
      throw std::invalid_argument(fmt::format("ROM DBC message '{}': no signal '{}'", spec.name, name));
  }
  b.id = b.codec->id();
  b.extended = b.codec->extended();
  b.data_id = static_cast<std::uint16_t>(b.codec->id() & 0xFFFFU);
  b.layout = e2e_layout(*b.codec, b.signal[f_crc], b.signal[f_counter]);
  return b;
}

std::size_t index_of(std::string_view name) {
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (name == specs[i].name) return i;
  }
  throw std::invalid_argument(
      fmt::format("ROM frames: no message named '{}' (the ROM DBC has DL_RomShuffleTi, "
                  "DL_RomShuffleTo, DL_RomLash, DL_RomStiffness, DL_RomDrivability)",
                  name));
}

std::array<RomBinding, rom_message_count> bind_all(const can::Codec& codec, const RomFramesConfig& config) {
  std::array<RomBinding, rom_message_count> out{};
  for (std::size_t i = 0; i < specs.size(); ++i) out[i] = bind_message(codec, specs[i]);
  for (const IdOverride& o : config.ids) {
    RomBinding& b = out[index_of(o.message)];
    if (o.id > can::max_extended_id)
      throw std::invalid_argument(
          fmt::format("ROM frames: id 0x{:X} for '{}' does not fit in 29 bits", o.id, o.message));
    b.id = o.id;
    b.extended = o.extended || o.id > can::max_standard_id;
  }
  for (const DataIdOverride& o : config.data_ids) out[index_of(o.message)].data_id = o.data_id;
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (out[i].id == out[j].id && out[i].extended == out[j].extended)
        throw std::invalid_argument(
            fmt::format("ROM frames: '{}' and '{}' both have id 0x{:X}", specs[j].name, specs[i].name, out[i].id));
    }
  }
  return out;
}

bool gear_ok(int gear) noexcept { return gear >= 1 && gear <= static_cast<int>(config::max_gears); }

RomField field_of(const RomBinding& b, std::span<const can::SignalValue> v, std::size_t field) noexcept {
  const auto s = static_cast<std::size_t>(b.signal[field]);
  if (!v[s].ok() || v[s].raw == all_ones(b.codec->layout(s))) return {};
  return {true, v[s].value};
}

// A 1-bit flag has no not-available value: all ones is "set".
bool flag_of(const RomBinding& b, std::span<const can::SignalValue> v, std::size_t field) noexcept {
  const auto s = static_cast<std::size_t>(b.signal[field]);
  return v[s].ok() && v[s].raw != 0;
}

template <class Entry>
void stamp(Entry& e, can::E2eStatus s, const can::CanFrame& f) noexcept {
  e.received = true;
  e.status = s;
  if (can::usable(s)) e.t_ns = f.timestamp_ns;
}

void apply_shuffle(const RomBinding& b, std::span<const can::SignalValue> v, ShuffleEntry& e) noexcept {
  e.freq_hz = field_of(b, v, f_a);
  e.zeta = field_of(b, v, f_b);
  e.events = field_of(b, v, f_c);
  e.freq_ci95_rel_pct = field_of(b, v, f_d);
  e.converged = flag_of(b, v, f_e);
}

void apply_lash(const RomBinding& b, std::span<const can::SignalValue> v, LashEntry& e) noexcept {
  e.lash_deg = field_of(b, v, f_a);
  e.events = field_of(b, v, f_b);
  e.ci95_rel_pct = field_of(b, v, f_c);
  e.converged = flag_of(b, v, f_d);
  e.birge_ratio = field_of(b, v, f_e);
}

void apply_stiffness(const RomBinding& b, std::span<const can::SignalValue> v, StiffnessEntry& e) noexcept {
  e.k_drive_nm_per_deg = field_of(b, v, f_a);
  e.k_coast_nm_per_deg = field_of(b, v, f_b);
  e.events = field_of(b, v, f_c);
}

void apply_drivability(const RomBinding& b, std::span<const can::SignalValue> v, DrivabilityEntry& e) noexcept {
  e.type = field_of(b, v, f_page);
  e.gear = field_of(b, v, f_a);
  e.vdv = field_of(b, v, f_b);
  e.twvdv = field_of(b, v, f_c);
  e.seat_accel_pp_g = field_of(b, v, f_d);
  e.lash_crossings = field_of(b, v, f_e);
}

}  // namespace

const char* message_name(RomMessage m) noexcept { return specs[static_cast<std::size_t>(m)].name; }

// ---- encoder ---------------------------------------------------------------------------------

RomFrameEncoder::RomFrameEncoder(const can::Database& db, const RomFramesConfig& config)
    : codec_(db), bind_(bind_all(codec_, config)), raw_(codec_.max_signal_count(), 0) {}

void RomFrameEncoder::put(RomMessage m, std::size_t field, double physical, bool available) noexcept {
  const RomBinding& b = bind_[static_cast<std::size_t>(m)];
  const auto s = static_cast<std::size_t>(b.signal[field]);
  std::uint64_t raw = 0;
  // The codec refuses NaN, infinity and anything outside [min, max]: those are not available.
  if (!available || !b.codec->to_raw(s, physical, raw).ok()) raw = all_ones(b.codec->layout(s));
  raw_[s] = raw;
}

void RomFrameEncoder::put_count(RomMessage m, std::size_t field, std::uint64_t n, bool available) noexcept {
  put(m, field, static_cast<double>(n < max_count ? n : max_count), available);
}

bool RomFrameEncoder::finish(RomMessage m, can::CanFrame& out) noexcept {
  const auto i = static_cast<std::size_t>(m);
  const RomBinding& b = bind_[i];
  raw_[static_cast<std::size_t>(b.signal[f_crc])] = 0;
  raw_[static_cast<std::size_t>(b.signal[f_counter])] = 0;
  if (!b.codec->encode_raw(std::span<const std::uint64_t>(raw_.data(), b.codec->signal_count()), out).ok())
    return false;
  out.id = b.id;
  out.flags = b.extended ? static_cast<std::uint8_t>(can::flag_extended) : std::uint8_t{0};
  return sender_[i].protect(b.data_id, b.layout, std::span<std::uint8_t>(out.data.data(), out.len));
}

bool RomFrameEncoder::encode_shuffle(estimate::EventKind kind, int gear, bool open, const ShuffleParams& p,
                                     bool available, can::CanFrame& out) noexcept {
  if (!gear_ok(gear)) return false;
  const RomMessage m = kind == estimate::EventKind::tip_in ? RomMessage::shuffle_ti : RomMessage::shuffle_to;
  const bool v = available && p.valid;
  raw_[static_cast<std::size_t>(binding(m).signal[f_page])] = static_cast<std::uint64_t>(gear) + (open ? 16U : 0U);
  put(m, f_a, p.freq_hz, v);
  put(m, f_b, p.zeta, v);
  put_count(m, f_c, p.n, v);
  const bool ci = v && p.freq_ci95_hz.valid && p.freq_hz > 0.0;
  put(m, f_d, ci ? 100.0 * p.freq_ci95_hz.half_width() / p.freq_hz : 0.0, ci);
  put(m, f_e, p.converged ? 1.0 : 0.0, true);
  return finish(m, out);
}

bool RomFrameEncoder::encode_lash(int gear, const LashParams& p, bool available, can::CanFrame& out) noexcept {
  if (!gear_ok(gear)) return false;
  constexpr RomMessage m = RomMessage::lash;
  const bool v = available && p.valid;
  raw_[static_cast<std::size_t>(binding(m).signal[f_page])] = static_cast<std::uint64_t>(gear);
  put(m, f_a, p.lash_deg, v);
  put_count(m, f_b, p.n, v);
  const bool ci = v && p.lash_ci95_deg.valid && p.lash_deg > 0.0;
  put(m, f_c, ci ? 100.0 * p.lash_ci95_deg.half_width() / p.lash_deg : 0.0, ci);
  put(m, f_d, p.converged ? 1.0 : 0.0, true);
  put(m, f_e, p.birge_ratio, v && p.n >= 2);
  return finish(m, out);
}

bool RomFrameEncoder::encode_stiffness(int gear, const LashParams& p, bool available, can::CanFrame& out) noexcept {
  if (!gear_ok(gear)) return false;
  constexpr RomMessage m = RomMessage::stiffness;
  const bool v = available && p.valid;
  raw_[static_cast<std::size_t>(binding(m).signal[f_page])] = static_cast<std::uint64_t>(gear);
  put(m, f_a, p.k_drive_nm_per_deg, v);
  put(m, f_b, p.k_coast_nm_per_deg, v);
  put_count(m, f_c, p.n, v);
  return finish(m, out);
}

bool RomFrameEncoder::encode_drivability(const DrivabilityRecord& r, can::CanFrame& out) noexcept {
  constexpr RomMessage m = RomMessage::drivability;
  put(m, f_page, static_cast<double>(r.type), true);
  put(m, f_a, static_cast<double>(r.gear), r.gear >= 0);
  put(m, f_b, r.vdv, true);
  put(m, f_c, r.twvdv, true);
  put(m, f_d, r.seat_accel_pp_g, true);
  put(m, f_e, static_cast<double>(r.lash_crossings), r.lash_crossings >= 0);
  return finish(m, out);
}

// ---- decoder ---------------------------------------------------------------------------------

RomFrameDecoder::RomFrameDecoder(const can::Database& db, const RomFramesConfig& config)
    : codec_(db), bind_(bind_all(codec_, config)), values_(codec_.max_signal_count()) {
  for (auto& c : checker_) c.configure(config.max_delta_counter);
}

void RomFrameDecoder::count(RomMessage m, can::E2eStatus s) noexcept {
  RomMessageCounts& c = counts_[static_cast<std::size_t>(m)];
  ++c.frames;
  if (s == can::E2eStatus::crc_error) ++c.crc_errors;
  if (s == can::E2eStatus::wrong_sequence) ++c.sequence_errors;
  if (s == can::E2eStatus::repeated) ++c.repeated;
  if (s == can::E2eStatus::ok_some_lost) ++c.some_lost;
}

std::optional<RomMessage> RomFrameDecoder::decode(const can::CanFrame& frame, RomTable& table) noexcept {
  for (std::size_t i = 0; i < bind_.size(); ++i) {
    const RomBinding& b = bind_[i];
    if (frame.id != b.id || frame.is_extended() != b.extended || frame.is_remote() || frame.is_error()) continue;
    const auto m = static_cast<RomMessage>(i);
    if (frame.len != b.codec->length() || frame.is_fd()) {
      ++counts_[i].frames;
      ++counts_[i].bad_frames;
      return m;
    }
    const can::E2eStatus s = checker_[i].check(b.data_id, b.layout, frame.payload());
    count(m, s);
    if (s != can::E2eStatus::crc_error && apply(m, frame, s, table)) {
      if (can::usable(s)) ++counts_[i].applied;
    } else if (s != can::E2eStatus::crc_error) {
      ++counts_[i].bad_frames;
    }
    return m;
  }
  ++other_frames_;
  return std::nullopt;
}

// False when the page is none the DBC defines (the value signals are multiplexed out).
bool RomFrameDecoder::apply(RomMessage m, const can::CanFrame& f, can::E2eStatus s, RomTable& table) noexcept {
  const RomBinding& b = bind_[static_cast<std::size_t>(m)];
  const std::span<can::SignalValue> v(values_.data(), b.codec->signal_count());
  b.codec->decode(f, v);
  if (m == RomMessage::drivability) {
    stamp(table.last_event, s, f);
    if (can::usable(s)) {
      apply_drivability(b, v, table.last_event);
      ++table.events_received;
    }
    return true;
  }
  if (!v[static_cast<std::size_t>(b.signal[f_a])].ok()) return false;
  const std::uint64_t page = v[static_cast<std::size_t>(b.signal[f_page])].raw;
  const std::size_t g = (page & 0x0FU) - 1U;  // the DBC's mux ranges keep it in 0..9
  const std::size_t open = (page >> 4U) & 1U;
  const bool use = can::usable(s);
  switch (m) {
    case RomMessage::shuffle_ti:
    case RomMessage::shuffle_to: {
      ShuffleEntry& e = (m == RomMessage::shuffle_ti ? table.ti : table.to)[g][open];
      stamp(e, s, f);
      if (use) apply_shuffle(b, v, e);
      break;
    }
    case RomMessage::lash:
      stamp(table.lash[g], s, f);
      if (use) apply_lash(b, v, table.lash[g]);
      break;
    case RomMessage::stiffness:
      stamp(table.stiffness[g], s, f);
      if (use) apply_stiffness(b, v, table.stiffness[g]);
      break;
    case RomMessage::drivability:
      break;
  }
  return true;
}

}  // namespace dl::rom

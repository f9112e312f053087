// codec.cpp — compiling messages into decoders, the decode loops, and encoding.
#include "can/codec.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "config/text.hpp"

namespace dl::can {

using config::format_number;

namespace {

static_assert(std::endian::native == std::endian::little, "the window loads assume a little-endian host");

constexpr std::size_t frame_bytes = max_fd_len;
constexpr std::size_t max_window_offset = frame_bytes - 8;

inline std::uint64_t load_le(const std::uint8_t* p) noexcept {
  std::uint64_t w = 0;
  std::memcpy(&w, p, sizeof w);
  return w;
}
inline std::uint64_t load_be(const std::uint8_t* p) noexcept { return __builtin_bswap64(load_le(p)); }
inline void store_le(std::uint8_t* p, std::uint64_t w) noexcept { std::memcpy(p, &w, sizeof w); }
inline void store_be(std::uint8_t* p, std::uint64_t w) noexcept { store_le(p, __builtin_bswap64(w)); }

constexpr std::uint64_t low_mask(std::uint32_t bits) noexcept {
  return bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
}

inline std::uint64_t sign_extend(std::uint64_t field, std::uint32_t bits) noexcept {
  const std::uint32_t unused = 64 - bits;
  return static_cast<std::uint64_t>(static_cast<std::int64_t>(field << unused) >> unused);
}

// Motorola start bits count the MSB in sawtooth order; the field's bits run through increasing
// "linear" positions where position 0 is the MSB of byte 0.
constexpr std::uint32_t motorola_linear(std::uint32_t start_bit) noexcept {
  return (start_bit / 8) * 8 + (7 - start_bit % 8);
}

SignalLayout layout_of(const Signal& s) {
  SignalLayout l;
  l.byte_order = s.byte_order;
  l.value_type = s.value_type;
  l.is_signed = s.is_signed;
  l.length = static_cast<std::uint8_t>(s.length);
  l.rshift = static_cast<std::uint8_t>(64 - s.length);
  l.start_bit = s.start_bit;
  l.factor = s.factor;
  l.offset = s.offset;
  l.minimum = s.minimum;
  l.maximum = s.maximum;
  l.has_range = s.has_range();
  const bool intel = s.byte_order == ByteOrder::little_endian;
  const std::uint64_t first = intel ? s.start_bit : motorola_linear(s.start_bit);  // lowest bit position
  const std::uint64_t last = first + s.length - 1;
  const std::uint64_t need = last / 8 + 1;
  if (need > frame_bytes) {
    l.kind = SignalLayout::Kind::outside;
    l.need_len = 0xFF;
    return l;
  }
  l.need_len = static_cast<std::uint8_t>(need);
  const std::uint64_t offset = std::min<std::uint64_t>(first / 8, max_window_offset);
  const std::uint64_t in_window = first - offset * 8;  // Intel: LSB index; Motorola: MSB index from the top
  if (in_window + s.length > 64) {
    l.kind = SignalLayout::Kind::wide;
    l.byte_offset = static_cast<std::uint8_t>(first / 8);
    return l;
  }
  l.kind = intel ? SignalLayout::Kind::intel : SignalLayout::Kind::motorola;
  l.byte_offset = static_cast<std::uint8_t>(offset);
  l.lshift = static_cast<std::uint8_t>(intel ? 64 - in_window - s.length : in_window);
  return l;
}

// A field that spans nine bytes (a long signal not aligned to a byte).
std::uint64_t extract_wide(const std::uint8_t* d, const SignalLayout& l) noexcept {
  const std::uint32_t b = l.byte_offset;
  const std::uint64_t extra = d[b + 8];
  if (l.byte_order == ByteOrder::little_endian) {
    const std::uint32_t sh = l.start_bit - b * 8;  // 1..7
    return ((load_le(d + b) >> sh) | (extra << (64 - sh))) & low_mask(l.length);
  }
  const std::uint32_t r = 72 - (motorola_linear(l.start_bit) - b * 8) - l.length;  // 0..7
  return ((load_be(d + b) << (8 - r)) | (extra >> r)) & low_mask(l.length);
}

void put_wide(std::uint8_t* d, const SignalLayout& l, std::uint64_t v) noexcept {
  const bool intel = l.byte_order == ByteOrder::little_endian;
  const std::uint32_t first = intel ? l.start_bit : motorola_linear(l.start_bit);
  for (std::uint32_t i = 0; i < l.length; ++i) {
    // Intel bit i of the value sits at position first + i; Motorola's MSB sits at `first`.
    const std::uint32_t pos = first + i;
    const std::uint32_t value_bit = intel ? i : l.length - 1 - i;
    const std::uint32_t byte = pos / 8;
    const std::uint32_t bit = intel ? pos % 8 : 7 - pos % 8;
    const auto mask = static_cast<std::uint8_t>(1U << bit);
    if (((v >> value_bit) & 1U) != 0) {
      d[byte] = static_cast<std::uint8_t>(d[byte] | mask);
    } else {
      d[byte] = static_cast<std::uint8_t>(d[byte] & ~mask);
    }
  }
}

template <bool big_endian, bool is_signed, class Field>
inline void run_fields(const std::vector<Field>& fields, const std::uint8_t* d, std::size_t len,
                       SignalValue* out) noexcept {
  for (const Field& f : fields) {
    const std::uint64_t w = big_endian ? load_be(d + f.byte_offset) : load_le(d + f.byte_offset);
    const std::uint64_t x = w << f.lshift;
    // Unsigned fields here are at most 63 bits, so the int64 conversion is exact either way.
    const std::int64_t v =
        is_signed ? static_cast<std::int64_t>(x) >> f.rshift : static_cast<std::int64_t>(x >> f.rshift);
    const bool present = len >= f.need_len;
    SignalValue& o = out[f.index];
    o.raw = present ? static_cast<std::uint64_t>(v) : 0;
    o.value = present ? static_cast<double>(v) * f.factor + f.offset : 0.0;
    o.status = present ? SignalStatus::ok : SignalStatus::absent;
  }
}

std::string hex_id(std::uint32_t id) {
  std::array<char, 16> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), id, 16);
  return "0x" + std::string(buf.data(), r.ptr);
}

// Fewest decimals n <= max_decimals with x * 10^n an integer (to the double's own rounding), or -1.
int decimal_places(double x) noexcept {
  if (!std::isfinite(x)) return -1;
  double scale = 1;
  for (int n = 0; n <= MessageCodec::max_decimals; ++n, scale *= 10) {
    const double scaled = x * scale;
    if (std::abs(scaled - std::round(scaled)) <= 1e-12 * std::abs(scaled)) return n;
  }
  return -1;
}

int signal_decimals(const SignalLayout& l) noexcept {
  if (l.value_type != ValueType::integer) return -1;
  const int f = decimal_places(l.factor);
  const int o = decimal_places(l.offset);
  return f < 0 || o < 0 ? -1 : std::max(f, o);
}

}  // namespace

MessageCodec::MessageCodec(const Message& message)
    : name_(message.name),
      id_(message.id),
      extended_(message.extended),
      is_fd_(message.is_fd),
      length_(std::min<std::uint32_t>(message.length, frame_bytes)) {
  layouts_.reserve(message.signals.size());
  for (const auto& s : message.signals) {
    layouts_.push_back(layout_of(s));
    decimals_.push_back(static_cast<std::int8_t>(signal_decimals(layouts_.back())));
    names_.push_back(s.name);
    short_names_.push_back(s.short_name);
    ValueLabels labels = s.value_labels;
    std::sort(labels.begin(), labels.end(), [](const ValueLabel& a, const ValueLabel& b) { return a.value < b.value; });
    labels_.push_back(std::move(labels));
  }
  compile_fields();
  compile_mux(message);
}

void MessageCodec::compile_fields() {
  for (std::size_t i = 0; i < layouts_.size(); ++i) {
    const SignalLayout& l = layouts_[i];
    const bool simple = (l.kind == SignalLayout::Kind::intel || l.kind == SignalLayout::Kind::motorola) &&
                        l.value_type == ValueType::integer && (l.is_signed || l.length < 64);
    if (!simple) {
      other_.push_back(static_cast<std::uint32_t>(i));
      continue;
    }
    const Field f{l.byte_offset, l.lshift, l.rshift, l.need_len, static_cast<std::uint32_t>(i), l.factor, l.offset};
    const bool intel = l.kind == SignalLayout::Kind::intel;
    (intel ? (l.is_signed ? intel_signed_ : intel_unsigned_) : (l.is_signed ? motorola_signed_ : motorola_unsigned_))
        .push_back(f);
  }
}

void MessageCodec::compile_mux(const Message& message) {
  const std::size_t n = message.signals.size();
  mux_of_.assign(n, -1);
  // Depth in the multiplexor tree, memoised; the parser has already broken any loop.
  constexpr std::uint32_t unknown = ~std::uint32_t{0};
  std::vector<std::uint32_t> depth(n, unknown);
  std::vector<std::size_t> walk;
  for (std::size_t i = 0; i < n; ++i) {
    walk.clear();
    std::int32_t at = static_cast<std::int32_t>(i);
    while (at != no_signal && depth[static_cast<std::size_t>(at)] == unknown && walk.size() <= n) {
      walk.push_back(static_cast<std::size_t>(at));
      at = message.signals[static_cast<std::size_t>(at)].multiplexor;
    }
    std::uint32_t d = at == no_signal || walk.size() > n ? 0 : depth[static_cast<std::size_t>(at)] + 1;
    for (auto w = walk.rbegin(); w != walk.rend(); ++w) depth[*w] = d++;
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> order;  // (depth, signal)
  for (std::size_t i = 0; i < n; ++i) {
    if (message.signals[i].is_multiplexed) order.emplace_back(depth[i], static_cast<std::uint32_t>(i));
  }
  std::stable_sort(order.begin(), order.end());
  for (const auto& [level, i] : order) {
    const Signal& s = message.signals[i];
    const auto mux = static_cast<std::uint32_t>(s.multiplexor);
    MuxCheck check{i, mux, low_mask(message.signals[mux].length), static_cast<std::uint32_t>(ranges_.size()),
                   static_cast<std::uint32_t>(s.mux_ranges.size())};
    ranges_.insert(ranges_.end(), s.mux_ranges.begin(), s.mux_ranges.end());
    mux_of_[i] = static_cast<std::int32_t>(mux_checks_.size());
    mux_checks_.push_back(check);
  }
}

bool MessageCodec::selected(const MuxCheck& check, std::uint64_t mux_raw) const noexcept {
  const std::uint64_t v = mux_raw & check.mux_mask;  // multiplexor values are unsigned bit fields
  for (std::uint32_t r = check.first_range; r < check.first_range + check.range_count; ++r) {
    if (v >= ranges_[r].low && v <= ranges_[r].high) return true;
  }
  return false;
}

void MessageCodec::apply_mux(std::span<SignalValue> out) const noexcept {
  for (const MuxCheck& c : mux_checks_) {
    SignalValue& s = out[c.index];
    const SignalValue& m = out[c.mux];
    if (s.status != SignalStatus::ok) continue;
    if (m.status != SignalStatus::ok) {
      s.status = m.status;
    } else if (!selected(c, m.raw)) {
      s.status = SignalStatus::inactive;
    }
  }
}

SignalValue MessageCodec::extract(const std::uint8_t* d, std::size_t len, std::size_t i) const noexcept {
  const SignalLayout& l = layouts_[i];
  SignalValue v;
  if (l.kind == SignalLayout::Kind::outside || len < l.need_len) return v;  // absent
  std::uint64_t field = 0;
  switch (l.kind) {
    case SignalLayout::Kind::intel:
      field = (load_le(d + l.byte_offset) << l.lshift) >> l.rshift;
      break;
    case SignalLayout::Kind::motorola:
      field = (load_be(d + l.byte_offset) << l.lshift) >> l.rshift;
      break;
    default:
      field = extract_wide(d, l);
      break;
  }
  v.raw = l.is_signed && l.value_type == ValueType::integer ? sign_extend(field, l.length) : field;
  v.value = to_physical(i, v.raw);
  v.status = SignalStatus::ok;
  return v;
}

double MessageCodec::to_physical(std::size_t i, std::uint64_t raw) const noexcept {
  const SignalLayout& l = layouts_[i];
  switch (l.value_type) {
    case ValueType::float32:
      return static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(raw))) * l.factor + l.offset;
    case ValueType::float64:
      return std::bit_cast<double>(raw) * l.factor + l.offset;
    default:
      break;
  }
  const double x = l.is_signed ? static_cast<double>(static_cast<std::int64_t>(raw)) : static_cast<double>(raw);
  return x * l.factor + l.offset;
}

void MessageCodec::decode(const CanFrame& frame, std::span<SignalValue> out) const noexcept {
  if (out.size() < layouts_.size()) return;  // misuse: never write past the caller's buffer
  const std::uint8_t* d = frame.data.data();
  const std::size_t len = std::min<std::size_t>(frame.len, frame_bytes);
  SignalValue* o = out.data();
  run_fields<false, false>(intel_unsigned_, d, len, o);
  run_fields<false, true>(intel_signed_, d, len, o);
  run_fields<true, false>(motorola_unsigned_, d, len, o);
  run_fields<true, true>(motorola_signed_, d, len, o);
  for (const std::uint32_t i : other_) o[i] = extract(d, len, i);
  if (!mux_checks_.empty()) apply_mux(out);
}

void MessageCodec::decode(std::span<const std::uint8_t> payload, std::span<SignalValue> out) const noexcept {
  CanFrame frame;
  frame.len = static_cast<std::uint8_t>(std::min(payload.size(), frame_bytes));
  if (frame.len != 0) std::memcpy(frame.data.data(), payload.data(), frame.len);  // data() may be null
  decode(frame, out);
}

SignalValue MessageCodec::decode_signal(const CanFrame& frame, std::size_t signal) const noexcept {
  const std::size_t len = std::min<std::size_t>(frame.len, frame_bytes);
  SignalValue v = extract(frame.data.data(), len, signal);
  if (!v.ok()) return v;
  // Same answer as decode(): an absent multiplexor anywhere up the chain makes the signal
  // absent; otherwise any unselected level makes it inactive.
  for (std::int32_t c = mux_of_[signal]; c >= 0;) {
    const MuxCheck& check = mux_checks_[static_cast<std::size_t>(c)];
    const SignalValue m = extract(frame.data.data(), len, check.mux);
    if (!m.ok()) {
      v.status = SignalStatus::absent;
      return v;
    }
    if (!selected(check, m.raw)) v.status = SignalStatus::inactive;
    c = mux_of_[check.mux];
  }
  return v;
}

void MessageCodec::init_frame(CanFrame& frame) const noexcept {
  frame = CanFrame{};
  frame.id = id_;
  if (extended_) frame.flags = static_cast<std::uint8_t>(frame.flags | flag_extended);
  if (is_fd_) frame.flags = static_cast<std::uint8_t>(frame.flags | flag_fd);
  frame.len =
      is_fd_ ? fd_dlc_to_len(len_to_fd_dlc(length_)) : static_cast<std::uint8_t>(std::min<std::uint32_t>(length_, 8));
}

EncodeStatus MessageCodec::to_raw(std::size_t i, double physical, std::uint64_t& raw) const noexcept {
  const auto index = static_cast<std::uint32_t>(i);
  if (i >= layouts_.size()) return {EncodeErrc::bad_signal, index, physical};
  const SignalLayout& l = layouts_[i];
  if (!std::isfinite(physical)) return {EncodeErrc::not_finite, index, physical};
  if (l.kind == SignalLayout::Kind::outside || l.factor == 0) return {EncodeErrc::not_encodable, index, physical};
  if (l.has_range) {
    // Values computed as raw * factor + offset may miss a bound by rounding noise.
    const double tol = std::fabs(l.factor) * 1e-6 + 1e-12 * std::max(std::fabs(l.minimum), std::fabs(l.maximum));
    if (physical < l.minimum - tol) return {EncodeErrc::below_minimum, index, physical};
    if (physical > l.maximum + tol) return {EncodeErrc::above_maximum, index, physical};
  }
  const double scaled = (physical - l.offset) / l.factor;
  if (l.value_type == ValueType::float32) {
    const auto f = static_cast<float>(scaled);
    if (!std::isfinite(f)) return {EncodeErrc::raw_out_of_range, index, physical};
    raw = std::bit_cast<std::uint32_t>(f);
    return {};
  }
  if (l.value_type == ValueType::float64) {
    raw = std::bit_cast<std::uint64_t>(scaled);
    return {};
  }
  const double r = std::round(scaled);
  const double lo = l.is_signed ? -std::ldexp(1.0, l.length - 1) : 0.0;
  const double hi_excl = std::ldexp(1.0, l.is_signed ? l.length - 1 : l.length);
  if (!(r >= lo && r < hi_excl)) return {EncodeErrc::raw_out_of_range, index, physical};
  raw = l.is_signed ? static_cast<std::uint64_t>(static_cast<std::int64_t>(r)) : static_cast<std::uint64_t>(r);
  return {};
}

void MessageCodec::put(std::uint8_t* d, std::size_t i, std::uint64_t raw) const noexcept {
  const SignalLayout& l = layouts_[i];
  const std::uint64_t v = raw & low_mask(l.length);
  const std::uint32_t sh = 64U - l.lshift - l.length;  // the field's LSB within the window
  const std::uint64_t mask = low_mask(l.length) << sh;
  switch (l.kind) {
    case SignalLayout::Kind::intel:
      store_le(d + l.byte_offset, (load_le(d + l.byte_offset) & ~mask) | (v << sh));
      break;
    case SignalLayout::Kind::motorola:
      store_be(d + l.byte_offset, (load_be(d + l.byte_offset) & ~mask) | (v << sh));
      break;
    case SignalLayout::Kind::wide:
      put_wide(d, l, v);
      break;
    case SignalLayout::Kind::outside:
      break;
  }
}

EncodeStatus MessageCodec::set_raw(CanFrame& frame, std::size_t i, std::uint64_t raw) const noexcept {
  const auto index = static_cast<std::uint32_t>(i);
  if (i >= layouts_.size()) return {EncodeErrc::bad_signal, index, static_cast<double>(raw)};
  const SignalLayout& l = layouts_[i];
  if (l.kind == SignalLayout::Kind::outside) return {EncodeErrc::not_encodable, index, static_cast<double>(raw)};
  const bool signed_int = l.is_signed && l.value_type == ValueType::integer;
  const bool fits =
      signed_int ? sign_extend(raw & low_mask(l.length), l.length) == raw : (raw & ~low_mask(l.length)) == 0;
  if (!fits) {
    const double shown = signed_int ? static_cast<double>(static_cast<std::int64_t>(raw)) : static_cast<double>(raw);
    return {EncodeErrc::raw_out_of_range, index, shown};
  }
  put(frame.data.data(), i, raw);
  return {};
}

EncodeStatus MessageCodec::set_physical(CanFrame& frame, std::size_t i, double physical) const noexcept {
  std::uint64_t raw = 0;
  const EncodeStatus status = to_raw(i, physical, raw);
  if (!status) return status;
  put(frame.data.data(), i, raw);
  return {};
}

template <class RawOf>
bool MessageCodec::active_for_encode(std::size_t signal, RawOf raw_of) const noexcept {
  for (std::int32_t c = mux_of_[signal]; c >= 0;) {
    const MuxCheck& check = mux_checks_[static_cast<std::size_t>(c)];
    std::uint64_t mux_raw = 0;
    if (!raw_of(check.mux, mux_raw) || !selected(check, mux_raw)) return false;
    c = mux_of_[check.mux];
  }
  return true;
}

EncodeStatus MessageCodec::encode(std::span<const double> physical, CanFrame& frame) const noexcept {
  init_frame(frame);
  if (physical.size() < layouts_.size()) {
    return {EncodeErrc::too_few_values, static_cast<std::uint32_t>(physical.size()), 0.0};
  }
  const auto raw_of = [&](std::size_t j, std::uint64_t& r) { return to_raw(j, physical[j], r).ok(); };
  for (std::size_t i = 0; i < layouts_.size(); ++i) {
    if (layouts_[i].kind == SignalLayout::Kind::outside) continue;  // never on the wire (a DBC defect)
    if (mux_of_[i] >= 0 && !active_for_encode(i, raw_of)) continue;
    const EncodeStatus status = set_physical(frame, i, physical[i]);
    if (!status) return status;
  }
  return {};
}

EncodeStatus MessageCodec::encode_raw(std::span<const std::uint64_t> raw, CanFrame& frame) const noexcept {
  init_frame(frame);
  if (raw.size() < layouts_.size()) return {EncodeErrc::too_few_values, static_cast<std::uint32_t>(raw.size()), 0.0};
  const auto raw_of = [&](std::size_t j, std::uint64_t& r) {
    r = raw[j];
    return true;
  };
  for (std::size_t i = 0; i < layouts_.size(); ++i) {
    if (layouts_[i].kind == SignalLayout::Kind::outside) continue;
    if (mux_of_[i] >= 0 && !active_for_encode(i, raw_of)) continue;
    const EncodeStatus status = set_raw(frame, i, raw[i]);
    if (!status) return status;
  }
  return {};
}

std::string MessageCodec::describe(const EncodeStatus& status) const {
  if (status.ok()) return "ok";
  std::string where = "message '" + name_ + "' (" + hex_id(id_) + (extended_ ? ", extended)" : ")");
  if (status.code == EncodeErrc::too_few_values) {
    return where + ": " + std::to_string(status.signal) + " values given for " + std::to_string(layouts_.size()) +
           " signals";
  }
  if (status.signal >= layouts_.size()) {
    return where + ": signal index " + std::to_string(status.signal) + " out of range (message has " +
           std::to_string(layouts_.size()) + " signals)";
  }
  const SignalLayout& l = layouts_[status.signal];
  where += " signal '" + names_[status.signal] + "': ";
  const std::string value = format_number(status.value);
  switch (status.code) {
    case EncodeErrc::not_finite:
      return where + "value " + value + " is not finite";
    case EncodeErrc::below_minimum:
      return where + "value " + value + " is below the minimum " + format_number(l.minimum);
    case EncodeErrc::above_maximum:
      return where + "value " + value + " is above the maximum " + format_number(l.maximum);
    case EncodeErrc::raw_out_of_range:
      return where + "value " + value + " does not fit in " + std::to_string(l.length) + " bits" +
             (l.is_signed ? " (signed)" : " (unsigned)");
    case EncodeErrc::not_encodable:
      return where + "cannot be encoded (factor 0 or outside the frame)";
    default:
      return where + "bad signal";
  }
}

std::int32_t MessageCodec::signal_index(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < names_.size(); ++i) {
    if (names_[i] == name) return static_cast<std::int32_t>(i);
  }
  for (std::size_t i = 0; i < short_names_.size(); ++i) {
    if (short_names_[i] == name) return static_cast<std::int32_t>(i);
  }
  return no_signal;
}

const std::string* MessageCodec::label(std::size_t signal, std::uint64_t raw) const noexcept {
  const ValueLabels& labels = labels_[signal];
  const auto key = static_cast<std::int64_t>(raw);
  const auto it = std::lower_bound(labels.begin(), labels.end(), key,
                                   [](const ValueLabel& a, std::int64_t k) { return a.value < k; });
  return it != labels.end() && it->value == key ? &it->label : nullptr;
}

bool MessageCodec::is_identity(std::size_t signal) const noexcept {
  const SignalLayout& l = layouts_[signal];
  return l.value_type == ValueType::integer && l.factor == 1 && l.offset == 0;
}

// ---- Codec ------------------------------------------------------------------------------------

Codec::Codec(const Database& db) : standard_(max_standard_id + 1, 0) {
  std::size_t extended_count = 0;
  for (const auto& m : db.messages) {
    if (m.is_pseudo) continue;
    messages_.emplace_back(m);
    max_signals_ = std::max(max_signals_, m.signals.size());
    extended_count += m.extended ? 1U : 0U;
  }
  std::size_t capacity = 16;
  while (capacity < 2 * extended_count) capacity *= 2;
  extended_keys_.assign(capacity, 0);
  extended_values_.assign(capacity, 0);
  std::uint32_t index = 0;
  for (const auto& m : db.messages) {
    if (m.is_pseudo) continue;
    if (!m.invalid_id) index_message(m.id, m.extended, index);
    ++index;
  }
}

namespace {
// J1939 and GMLAN ids differ mostly in their middle bits; mix them all into the low ones.
inline std::size_t slot_of(std::uint32_t id, std::size_t capacity) noexcept {
  std::uint32_t h = id;
  h ^= h >> 16U;
  h *= 0x45D9F3BU;
  h ^= h >> 16U;
  return static_cast<std::size_t>(h) & (capacity - 1);
}
}  // namespace

void Codec::index_message(std::uint32_t id, bool extended, std::uint32_t index) {
  if (!extended) {
    if (standard_[id] == 0) standard_[id] = index + 1;  // the first definition wins
    return;
  }
  const std::size_t capacity = extended_keys_.size();
  for (std::size_t s = slot_of(id, capacity);; s = (s + 1) & (capacity - 1)) {
    if (extended_keys_[s] == id + 1) return;
    if (extended_keys_[s] == 0) {
      extended_keys_[s] = id + 1;
      extended_values_[s] = index;
      return;
    }
  }
}

std::int32_t Codec::find_index(std::uint32_t id, bool extended) const noexcept {
  if (!extended) {
    if (id > max_standard_id || standard_.empty()) return -1;
    return static_cast<std::int32_t>(standard_[id]) - 1;
  }
  const std::size_t capacity = extended_keys_.size();
  if (capacity == 0 || id > max_extended_id) return -1;
  for (std::size_t s = slot_of(id, capacity);; s = (s + 1) & (capacity - 1)) {
    if (extended_keys_[s] == id + 1) return static_cast<std::int32_t>(extended_values_[s]);
    if (extended_keys_[s] == 0) return -1;
  }
}

const MessageCodec* Codec::find(std::uint32_t id, bool extended) const noexcept {
  const std::int32_t i = find_index(id, extended);
  return i < 0 ? nullptr : &messages_[static_cast<std::size_t>(i)];
}

const MessageCodec* Codec::find(const CanFrame& frame) const noexcept {
  if (frame.is_error() || frame.is_remote()) return nullptr;
  return find(frame.id, frame.is_extended());
}

const MessageCodec* Codec::find(std::string_view message_name) const noexcept {
  for (const auto& m : messages_) {
    if (m.name() == message_name) return &m;
  }
  return nullptr;
}

// ---- SignalSelection ----------------------------------------------------------------------------

SignalSelection::SignalSelection(const Codec& codec, std::span<const SignalRef> refs)
    : codec_(&codec), slot_count_(refs.size()) {
  std::vector<std::pair<std::uint32_t, General>> found;  // (message index, slot + signal)
  for (std::size_t slot = 0; slot < refs.size(); ++slot) {
    const MessageCodec* m = codec.find(refs[slot].message);
    if (m == nullptr) throw std::invalid_argument("no message '" + refs[slot].message + "' in the DBC");
    const std::int32_t s = m->signal_index(refs[slot].signal);
    if (s == no_signal) {
      throw std::invalid_argument("message '" + refs[slot].message + "' has no signal '" + refs[slot].signal + "'");
    }
    const auto index = static_cast<std::uint32_t>(m - codec.messages().data());
    found.emplace_back(index, General{static_cast<std::uint32_t>(slot), static_cast<std::uint32_t>(s)});
  }
  std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  compile(codec, found);
}

namespace {

// The field group a signal's compiled form belongs to (0..3 as in SignalSelection::Group), or 4
// for the general path: floats, 64-bit unsigned, wide or outside fields, multiplexed signals.
std::uint32_t field_group(const MessageCodec& m, std::uint32_t signal) noexcept {
  const SignalLayout& l = m.layout(signal);
  const bool simple = (l.kind == SignalLayout::Kind::intel || l.kind == SignalLayout::Kind::motorola) &&
                      l.value_type == ValueType::integer && (l.is_signed || l.length < 64) &&
                      !m.is_muxed_signal(signal);
  if (!simple) return 4;
  return (l.kind == SignalLayout::Kind::motorola ? 2U : 0U) + (l.is_signed ? 1U : 0U);
}

}  // namespace

// Each message's bound signals into the groups of Group, in slot order within a group.
void SignalSelection::compile(const Codec& codec, std::vector<std::pair<std::uint32_t, General>>& found) {
  groups_.assign(codec.messages().size(), Group{});
  for (std::size_t at = 0, end = 0; at < found.size(); at = end) {
    const std::uint32_t index = found[at].first;
    while (end < found.size() && found[end].first == index) ++end;
    const MessageCodec& m = codec.messages()[index];
    Group& g = groups_[index];
    for (std::uint32_t group = 0; group < 4; ++group) {
      g.field_begin[group] = static_cast<std::uint32_t>(fields_.size());
      for (std::size_t k = at; k < end; ++k) {
        const General& b = found[k].second;
        if (field_group(m, b.signal) != group) continue;
        const SignalLayout& l = m.layout(b.signal);
        fields_.push_back({l.byte_offset, l.lshift, l.rshift, l.need_len, b.slot, b.signal, l.factor, l.offset});
      }
    }
    g.field_begin[4] = static_cast<std::uint32_t>(fields_.size());
    g.general_begin = static_cast<std::uint32_t>(general_.size());
    for (std::size_t k = at; k < end; ++k) {
      if (field_group(m, found[k].second.signal) == 4) general_.push_back(found[k].second);
    }
    g.general_end = static_cast<std::uint32_t>(general_.size());
    max_per_message_ = std::max(max_per_message_, end - at);
    ids_.emplace_back(m.id(), m.extended());
  }
}

namespace {

template <bool big_endian, bool is_signed, class Field>
inline std::size_t run_selected(const Field* f, const Field* end, const std::uint8_t* d, std::size_t len,
                                SlotValue* out) noexcept {
  std::size_t n = 0;
  for (; f != end; ++f) {
    const std::uint64_t w = big_endian ? load_be(d + f->byte_offset) : load_le(d + f->byte_offset);
    const std::uint64_t x = w << f->lshift;
    const std::int64_t v =
        is_signed ? static_cast<std::int64_t>(x) >> f->rshift : static_cast<std::int64_t>(x >> f->rshift);
    out[n] = {f->slot, static_cast<double>(v) * f->factor + f->offset};
    n += len >= f->need_len ? 1 : 0;  // an absent field is overwritten by the next one
  }
  return n;
}

}  // namespace

std::size_t SignalSelection::bound_count(std::int32_t index) const noexcept {
  if (index < 0 || static_cast<std::size_t>(index) >= groups_.size()) return 0;
  const Group& g = groups_[static_cast<std::size_t>(index)];
  return (g.field_begin[4] - g.field_begin[0]) + (g.general_end - g.general_begin);
}

std::size_t SignalSelection::decode(std::int32_t index, const CanFrame& frame,
                                    std::span<SlotValue> out) const noexcept {
  if (out.size() < bound_count(index) || bound_count(index) == 0) return 0;
  const Group& g = groups_[static_cast<std::size_t>(index)];
  const std::uint8_t* d = frame.data.data();
  const std::size_t len = std::min<std::size_t>(frame.len, frame_bytes);
  const Field* f = fields_.data();
  SlotValue* o = out.data();
  std::size_t n = run_selected<false, false>(f + g.field_begin[0], f + g.field_begin[1], d, len, o);
  n += run_selected<false, true>(f + g.field_begin[1], f + g.field_begin[2], d, len, o + n);
  n += run_selected<true, false>(f + g.field_begin[2], f + g.field_begin[3], d, len, o + n);
  n += run_selected<true, true>(f + g.field_begin[3], f + g.field_begin[4], d, len, o + n);
  const MessageCodec& m = codec_->messages()[static_cast<std::size_t>(index)];
  for (std::uint32_t k = g.general_begin; k < g.general_end; ++k) {
    const SignalValue v = m.decode_signal(frame, general_[k].signal);
    if (v.ok()) o[n++] = {general_[k].slot, v.value};
  }
  return n;
}

// The slot-array form (tests, tools): one signal at a time through the general path, which
// gives the same values as the compiled fields (the codec's property tests hold them equal).
std::size_t SignalSelection::decode(const CanFrame& frame, std::span<double> values,
                                    std::span<std::int64_t> stamp_ns) const noexcept {
  if (frame.is_error() || frame.is_remote()) return 0;
  const std::int32_t index = codec_->find_index(frame.id, frame.is_extended());
  if (bound_count(index) == 0) return 0;
  const Group& g = groups_[static_cast<std::size_t>(index)];
  const MessageCodec& m = codec_->messages()[static_cast<std::size_t>(index)];
  std::size_t written = 0;
  const auto put = [&](std::uint32_t slot, std::uint32_t signal) {
    const SignalValue v = m.decode_signal(frame, signal);
    if (!v.ok() || slot >= values.size()) return;
    values[slot] = v.value;
    if (slot < stamp_ns.size()) stamp_ns[slot] = frame.timestamp_ns;
    ++written;
  };
  for (std::uint32_t k = g.field_begin[0]; k < g.field_begin[4]; ++k) put(fields_[k].slot, fields_[k].signal);
  for (std::uint32_t k = g.general_begin; k < g.general_end; ++k) put(general_[k].slot, general_[k].signal);
  return written;
}

}  // namespace dl::can

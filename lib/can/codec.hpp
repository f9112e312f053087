// codec.hpp — compiled DBC decoders and encoders.
//
// Design note. Each message is compiled once (MessageCodec) into extraction recipes: for every
// signal a byte offset of a 64-bit window, loaded little-endian (Intel) or big-endian (Motorola,
// via a byte swap), and two shifts that cut the field out and sign-extend it in one step:
//     raw = (window << lshift) >> rshift          (arithmetic shift for signed signals)
// Recipes are grouped by kind (Intel/Motorola x signed/unsigned), so the inner loops have no
// branch on byte order; floats, 64-bit unsigned fields and fields wider than one window take a
// separate, rarely used path. Payload bytes are read with memcpy from the frame's 64-byte array
// (windows are clamped to start at byte 56 at most), never through a cast.
//
// Decoding never allocates. Every signal gets a SignalValue: the raw value exactly (64 bits; for
// signed signals the sign-extended two's complement, for floats the IEEE bits), the physical
// value raw * factor + offset, and a status: `ok`, `absent` (the frame is shorter than the
// signal's last byte) or `inactive` (multiplexed out: its multiplexor is not present or its raw
// value is outside the signal's SG_MUL_VAL_ ranges; nested multiplexors are followed).
//
// Encoding rounds physical values to the nearest raw value and refuses, with a status naming the
// signal, anything outside the DBC's [min, max] (when the DBC gives one) or the raw bit width;
// it never wraps. encode_raw() takes raw values directly (all 64 bits reach the frame).
//
// Codec holds one MessageCodec per message and finds a frame's decoder in O(1) (a 2048-entry
// table for standard ids, an open-addressing hash for extended ones). SignalSelection binds a
// few (message, signal) pairs to slots for the daemon: "frame in → these doubles out".
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "can/can_frame.hpp"
#include "can/dbc.hpp"

namespace dl::can {

enum class SignalStatus : std::uint8_t {
  ok,        // decoded from the frame
  absent,    // the frame is too short to hold it
  inactive,  // its multiplexor selects another page
};

struct SignalValue {
  double value = 0;       // physical: raw * factor + offset (floats: the float's value scaled)
  std::uint64_t raw = 0;  // exact raw bits; signed signals sign-extended
  SignalStatus status = SignalStatus::absent;

  [[nodiscard]] std::int64_t raw_signed() const noexcept { return static_cast<std::int64_t>(raw); }
  [[nodiscard]] bool ok() const noexcept { return status == SignalStatus::ok; }
};

enum class EncodeErrc : std::uint8_t {
  ok,
  not_finite,        // NaN or infinity given
  below_minimum,     // under the DBC minimum
  above_maximum,     // over the DBC maximum
  raw_out_of_range,  // the raw value does not fit the signal's bits
  bad_signal,        // signal index out of range
  too_few_values,    // encode()/encode_raw() given fewer values than the message has signals
  not_encodable,     // factor 0, or the signal lies outside the 64-byte frame
};

struct EncodeStatus {
  EncodeErrc code = EncodeErrc::ok;
  std::uint32_t signal = 0;  // index of the offending signal (too_few_values: the count given)
  double value = 0;          // the value that was refused (physical, or raw for encode_raw)
  [[nodiscard]] bool ok() const noexcept { return code == EncodeErrc::ok; }
  explicit operator bool() const noexcept { return ok(); }
};

// How one signal is cut out of the frame; computed once at load.
struct SignalLayout {
  enum class Kind : std::uint8_t { intel, motorola, wide, outside };
  Kind kind = Kind::intel;
  ByteOrder byte_order = ByteOrder::little_endian;
  ValueType value_type = ValueType::integer;
  bool is_signed = false;
  std::uint8_t length = 0;
  std::uint8_t byte_offset = 0;  // start of the 64-bit window (<= 56)
  std::uint8_t lshift = 0;       // window << lshift puts the field's MSB at bit 63
  std::uint8_t rshift = 0;       // 64 - length
  std::uint8_t need_len = 0;     // bytes the frame must carry (last byte touched + 1)
  std::uint32_t start_bit = 0;
  double factor = 1;
  double offset = 0;
  double minimum = 0;
  double maximum = 0;
  bool has_range = false;
};

class MessageCodec {
 public:
  explicit MessageCodec(const Message& message);

  // Decodes every signal into out[0..signal_count()); out must be at least that long.
  void decode(const CanFrame& frame, std::span<SignalValue> out) const noexcept;
  // Same for a bare payload (copied into a 64-byte buffer first).
  void decode(std::span<const std::uint8_t> payload, std::span<SignalValue> out) const noexcept;
  // One signal, multiplexor chain included (for SignalSelection).
  [[nodiscard]] SignalValue decode_signal(const CanFrame& frame, std::size_t signal) const noexcept;

  // Sets id, flags, length (the DBC length, rounded up to an FD step) and zero data.
  void init_frame(CanFrame& frame) const noexcept;
  // physical[i] / raw[i] for signal i; signals that the multiplexor values in the input make
  // inactive are not written, nor signals lying beyond 64 bytes. The frame is initialised first.
  [[nodiscard]] EncodeStatus encode(std::span<const double> physical, CanFrame& frame) const noexcept;
  [[nodiscard]] EncodeStatus encode_raw(std::span<const std::uint64_t> raw, CanFrame& frame) const noexcept;
  // Writes one signal into an initialised frame, leaving the other bits alone.
  [[nodiscard]] EncodeStatus set_physical(CanFrame& frame, std::size_t signal, double physical) const noexcept;
  [[nodiscard]] EncodeStatus set_raw(CanFrame& frame, std::size_t signal, std::uint64_t raw) const noexcept;
  // Physical value → raw value as encode() would write it.
  [[nodiscard]] EncodeStatus to_raw(std::size_t signal, double physical, std::uint64_t& raw) const noexcept;
  // Raw bits → physical value.
  [[nodiscard]] double to_physical(std::size_t signal, std::uint64_t raw) const noexcept;
  // "message 'Foo' (0x123) signal 'Bar': 300 above the maximum 270.47"
  [[nodiscard]] std::string describe(const EncodeStatus& status) const;

  [[nodiscard]] std::size_t signal_count() const noexcept { return layouts_.size(); }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] std::uint32_t id() const noexcept { return id_; }
  [[nodiscard]] bool extended() const noexcept { return extended_; }
  [[nodiscard]] bool is_fd() const noexcept { return is_fd_; }
  [[nodiscard]] std::uint32_t length() const noexcept { return length_; }
  [[nodiscard]] bool is_multiplexed() const noexcept { return !mux_checks_.empty(); }
  // True if signal i is selected by a multiplexor.
  [[nodiscard]] bool is_muxed_signal(std::size_t i) const noexcept { return mux_of_[i] >= 0; }
  [[nodiscard]] const std::string& signal_name(std::size_t i) const noexcept { return names_[i]; }
  [[nodiscard]] std::int32_t signal_index(std::string_view name) const noexcept;  // or no_signal
  [[nodiscard]] const SignalLayout& layout(std::size_t i) const noexcept { return layouts_[i]; }
  // Value-table label for a raw value, or nullptr.
  [[nodiscard]] const std::string* label(std::size_t signal, std::uint64_t raw) const noexcept;
  // True if the value is printed exactly as an integer (integer type, factor 1, offset 0).
  [[nodiscard]] bool is_identity(std::size_t signal) const noexcept;
  // Decimals that show every physical value of an integer signal exactly as the DBC's resolution
  // makes it (factor 0.1 -> 1, 0.05 -> 2, 0.0625 -> 4, offset included), so that 523.8 is not
  // printed as 523.8000000000001; -1 when factor or offset is no decimal of at most
  // max_decimals places (1/3) or the signal is a float: print the shortest round-trip form.
  [[nodiscard]] int decimals(std::size_t signal) const noexcept { return decimals_[signal]; }
  static constexpr int max_decimals = 9;

 private:
  struct Field {  // hot-loop copy of a layout
    std::uint8_t byte_offset;
    std::uint8_t lshift;
    std::uint8_t rshift;
    std::uint8_t need_len;
    std::uint32_t index;
    double factor;
    double offset;
  };
  struct MuxCheck {  // signal `index` is active iff `mux` is ok and its value is in a range
    std::uint32_t index;
    std::uint32_t mux;
    std::uint64_t mux_mask;
    std::uint32_t first_range;
    std::uint32_t range_count;
  };

  void compile_fields();
  void compile_mux(const Message& message);
  void apply_mux(std::span<SignalValue> out) const noexcept;
  [[nodiscard]] bool selected(const MuxCheck& check, std::uint64_t mux_raw) const noexcept;
  template <class RawOf>
  [[nodiscard]] bool active_for_encode(std::size_t signal, RawOf raw_of) const noexcept;
  void put(std::uint8_t* data, std::size_t signal, std::uint64_t raw) const noexcept;
  [[nodiscard]] SignalValue extract(const std::uint8_t* data, std::size_t len, std::size_t i) const noexcept;

  std::string name_;
  std::uint32_t id_ = 0;
  bool extended_ = false;
  bool is_fd_ = false;
  std::uint32_t length_ = 0;
  std::vector<SignalLayout> layouts_;
  std::vector<std::string> names_;
  std::vector<std::string> short_names_;
  std::vector<ValueLabels> labels_;
  std::vector<std::int8_t> decimals_;
  std::vector<Field> intel_unsigned_;
  std::vector<Field> intel_signed_;
  std::vector<Field> motorola_unsigned_;
  std::vector<Field> motorola_signed_;
  std::vector<std::uint32_t> other_;  // floats, 64-bit unsigned, wide and outside fields
  std::vector<MuxCheck> mux_checks_;  // multiplexors before the signals they select
  std::vector<std::int32_t> mux_of_;  // per signal: index of its MuxCheck, or -1
  std::vector<MuxRange> ranges_;
};

class Codec {
 public:
  Codec() = default;
  explicit Codec(const Database& db);

  // Decoder for a frame, or nullptr (unknown id, remote or error frame).
  [[nodiscard]] const MessageCodec* find(const CanFrame& frame) const noexcept;
  [[nodiscard]] const MessageCodec* find(std::uint32_t id, bool extended) const noexcept;
  [[nodiscard]] std::int32_t find_index(std::uint32_t id, bool extended) const noexcept;  // or -1
  [[nodiscard]] const MessageCodec* find(std::string_view message_name) const noexcept;
  [[nodiscard]] const std::vector<MessageCodec>& messages() const noexcept { return messages_; }
  [[nodiscard]] std::size_t max_signal_count() const noexcept { return max_signals_; }

 private:
  void index_message(std::uint32_t id, bool extended, std::uint32_t index);

  std::vector<MessageCodec> messages_;        // in DBC order; the pseudo-message is left out
  std::vector<std::uint32_t> standard_;       // 2048 entries: message index + 1, 0 = none
  std::vector<std::uint32_t> extended_keys_;  // open addressing, key = id + 1 (0 = empty)
  std::vector<std::uint32_t> extended_values_;
  std::size_t max_signals_ = 0;
};

struct SignalRef {
  std::string message;
  std::string signal;
};

// One decoded bound signal: its slot in the selection and its physical value.
struct SlotValue {
  std::uint32_t slot = 0;
  double value = 0.0;
};

// A few signals bound to slots: decode() writes the present ones of a frame into their slots.
//
// Design note. This is the per-frame path of the daemon, so the bound signals are compiled at
// construction into the same grouped fields MessageCodec::decode() runs (little/big endian x
// unsigned/signed integer fields of at most 64 bits, one branch-free loop each); only floats,
// wide and multiplexed signals take the general per-signal path. The caller that has already
// looked the frame up (Codec::find_index) passes the index, so a frame is looked up once.
class SignalSelection {
 public:
  // Throws std::invalid_argument naming the first message or signal that does not exist.
  SignalSelection(const Codec& codec, std::span<const SignalRef> refs);

  // The bound signals of message `index` (Codec::find_index of the frame's id) that the frame
  // carries and has active, as (slot, value) in out; returns how many. `out` must hold
  // bound_count(index) entries (max_bound_per_message() always suffices).
  std::size_t decode(std::int32_t index, const CanFrame& frame, std::span<SlotValue> out) const noexcept;
  // Writes values[slot] (and stamp_ns[slot] = frame.timestamp_ns when stamp_ns is not empty) for
  // each bound signal the frame carries and has present; returns how many were written.
  std::size_t decode(const CanFrame& frame, std::span<double> values,
                     std::span<std::int64_t> stamp_ns = {}) const noexcept;
  // Bound signals of message `index` (0 for an unknown index).
  [[nodiscard]] std::size_t bound_count(std::int32_t index) const noexcept;
  [[nodiscard]] std::size_t max_bound_per_message() const noexcept { return max_per_message_; }
  [[nodiscard]] std::size_t size() const noexcept { return slot_count_; }
  // Frame ids that carry at least one bound signal (for SocketCAN receive filters).
  [[nodiscard]] const std::vector<std::pair<std::uint32_t, bool>>& frame_ids() const noexcept { return ids_; }

 private:
  struct Field {  // a simple integer field, as MessageCodec compiles it, with its slot
    std::uint8_t byte_offset;
    std::uint8_t lshift;
    std::uint8_t rshift;
    std::uint8_t need_len;
    std::uint32_t slot;
    std::uint32_t signal;
    double factor;
    double offset;
  };
  struct General {  // any other signal: MessageCodec::decode_signal
    std::uint32_t slot;
    std::uint32_t signal;
  };
  // Per message: where its fields of each group start in fields_ (groups in the order
  // intel unsigned, intel signed, motorola unsigned, motorola signed), and its general signals.
  struct Group {
    std::array<std::uint32_t, 5> field_begin{};  // [4] = end of the last group
    std::uint32_t general_begin = 0;
    std::uint32_t general_end = 0;
  };

  void compile(const Codec& codec, std::vector<std::pair<std::uint32_t, General>>& found);

  const Codec* codec_ = nullptr;
  std::vector<Group> groups_;  // by codec message index
  std::vector<Field> fields_;
  std::vector<General> general_;
  std::vector<std::pair<std::uint32_t, bool>> ids_;
  std::size_t slot_count_ = 0;
  std::size_t max_per_message_ = 0;
};

}  // namespace dl::can

// rom_frames.hpp — the ROM parameters as CAN frames (dbc/drivelined_rom.dbc) and back.
//
// Design note. The frames are described by the ROM DBC, not by code: the encoder binds each of
// the five messages' signals by name once (prefix + field, e.g. "Ti" + "Freq"), so a reviewer
// reads the layout in one place and a controller team's tools decode the same file. Every value
// goes out through the codec's own physical-to-raw conversion (rounding, [min, max], bit width);
// whatever it refuses (NaN, infinity, outside the range) and every value of a withheld item goes
// out as the field's all-ones raw value, "not available", never clipped into range. Event counts
// are the one exception: they saturate at the largest number (1022 = "1022 or more").
//
// Counter and CRC come from can/e2e.hpp: one E2eSender per message (its counter runs across the
// pages), CRC over the message's data id and the payload. CAN ids and data ids default to the
// DBC's id; a RomFramesConfig remaps either per message name (an id above 0x7FF is extended, or
// say so), decided at construction. Encoding and decoding allocate nothing after construction.
//
// The decoder is what a controller does: find the message by id, check CRC and counter per data
// id, and only for a usable verdict (ok, first, ok_some_lost) copy the page's fields into the
// RomTable; every entry keeps its last verdict and "not available" stays not available.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "can/can_frame.hpp"
#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "can/e2e.hpp"
#include "config/gears.hpp"
#include "rom/rom_store.hpp"

namespace dl::rom {

enum class RomMessage : std::uint8_t { shuffle_ti, shuffle_to, lash, stiffness, drivability };
inline constexpr std::size_t rom_message_count = 5;
[[nodiscard]] const char* message_name(RomMessage m) noexcept;  // "DL_RomShuffleTi", ...

// One detected event's drivability figures; NaN (or lash_crossings < 0) = not available.
enum class DrivabilityType : std::uint8_t { ti, to, sb };
struct DrivabilityRecord {
  DrivabilityType type = DrivabilityType::ti;
  int gear = 0;                                             // 1..10, 0 unknown
  double vdv = std::numeric_limits<double>::quiet_NaN();    // m/s^1.75
  double twvdv = std::numeric_limits<double>::quiet_NaN();  // m/s^1.75
  double seat_accel_pp_g = std::numeric_limits<double>::quiet_NaN();
  int lash_crossings = -1;
};

struct IdOverride {
  std::string message;  // DBC message name
  std::uint32_t id = 0;
  bool extended = false;  // forced on above 0x7FF
};
struct DataIdOverride {
  std::string message;
  std::uint16_t data_id = 0;
};
struct RomFramesConfig {
  std::vector<IdOverride> ids;
  std::vector<DataIdOverride> data_ids;
  std::uint8_t max_delta_counter = 2;  // receiver: largest accepted counter step (E2eChecker)
};

// A received field: not available is kept as such.
struct RomField {
  bool available = false;
  double value = 0.0;
};

struct ShuffleEntry {
  bool received = false;                          // a frame with a good CRC arrived for this page
  can::E2eStatus status = can::E2eStatus::first;  // verdict of the page's last frame
  std::int64_t t_ns = 0;                          // time of the last applied frame
  RomField freq_hz, zeta, events, freq_ci95_rel_pct;
  bool converged = false;
};
struct LashEntry {
  bool received = false;
  can::E2eStatus status = can::E2eStatus::first;
  std::int64_t t_ns = 0;
  RomField lash_deg, events, ci95_rel_pct, birge_ratio;
  bool converged = false;
};
struct StiffnessEntry {
  bool received = false;
  can::E2eStatus status = can::E2eStatus::first;
  std::int64_t t_ns = 0;
  RomField k_drive_nm_per_deg, k_coast_nm_per_deg, events;
};
struct DrivabilityEntry {
  bool received = false;
  can::E2eStatus status = can::E2eStatus::first;
  std::int64_t t_ns = 0;
  RomField type, gear, vdv, twvdv, seat_accel_pp_g, lash_crossings;
};

// What a listener knows: [gear - 1][0 locked, 1 open] for the shuffle pages.
struct RomTable {
  std::array<std::array<ShuffleEntry, 2>, config::max_gears> ti{};
  std::array<std::array<ShuffleEntry, 2>, config::max_gears> to{};
  std::array<LashEntry, config::max_gears> lash{};
  std::array<StiffnessEntry, config::max_gears> stiffness{};
  DrivabilityEntry last_event{};
  std::uint64_t events_received = 0;
};

// Per message counts at the receiver.
struct RomMessageCounts {
  std::uint64_t frames = 0;
  std::uint64_t applied = 0;  // usable verdict, page valid: copied into the table
  std::uint64_t crc_errors = 0;
  std::uint64_t sequence_errors = 0;  // wrong_sequence
  std::uint64_t repeated = 0;
  std::uint64_t some_lost = 0;   // ok_some_lost verdicts
  std::uint64_t bad_frames = 0;  // wrong length, or a page outside the DBC's
};

// The message binding both directions share.
struct RomBinding {
  const can::MessageCodec* codec = nullptr;
  std::uint32_t id = 0;
  bool extended = false;
  std::uint16_t data_id = 0;
  can::E2eLayout layout{};
  std::array<std::int32_t, 8> signal{};  // by field (see rom_frames.cpp), -1 absent
};

class RomFrameEncoder {
 public:
  // Throws std::invalid_argument naming the message or signal the DBC lacks, an override naming
  // no message, or an id that does not fit.
  explicit RomFrameEncoder(const can::Database& db, const RomFramesConfig& config = {});
  RomFrameEncoder(const RomFrameEncoder&) = delete;  // the bindings point into codec_
  RomFrameEncoder& operator=(const RomFrameEncoder&) = delete;

  // `available` false sends the page with every value not available (a withheld item).
  // False only when the gear is outside 1..10 (no frame written).
  bool encode_shuffle(estimate::EventKind kind, int gear, bool open, const ShuffleParams& p, bool available,
                      can::CanFrame& out) noexcept;
  bool encode_lash(int gear, const LashParams& p, bool available, can::CanFrame& out) noexcept;
  bool encode_stiffness(int gear, const LashParams& p, bool available, can::CanFrame& out) noexcept;
  bool encode_drivability(const DrivabilityRecord& r, can::CanFrame& out) noexcept;

  [[nodiscard]] const RomBinding& binding(RomMessage m) const noexcept { return bind_[static_cast<std::size_t>(m)]; }

 private:
  void put(RomMessage m, std::size_t field, double physical, bool available) noexcept;
  void put_count(RomMessage m, std::size_t field, std::uint64_t n, bool available) noexcept;
  bool finish(RomMessage m, can::CanFrame& out) noexcept;

  can::Codec codec_;
  std::array<RomBinding, rom_message_count> bind_{};
  std::array<can::E2eSender, rom_message_count> sender_{};
  std::vector<std::uint64_t> raw_;
};

class RomFrameDecoder {
 public:
  // Throws as RomFrameEncoder.
  explicit RomFrameDecoder(const can::Database& db, const RomFramesConfig& config = {});
  RomFrameDecoder(const RomFrameDecoder&) = delete;  // the bindings point into codec_
  RomFrameDecoder& operator=(const RomFrameDecoder&) = delete;

  // The message the frame is, or nullopt for any other id (counted in other_frames()).
  std::optional<RomMessage> decode(const can::CanFrame& frame, RomTable& table) noexcept;

  [[nodiscard]] const RomMessageCounts& counts(RomMessage m) const noexcept {
    return counts_[static_cast<std::size_t>(m)];
  }
  [[nodiscard]] std::uint64_t other_frames() const noexcept { return other_frames_; }
  [[nodiscard]] const RomBinding& binding(RomMessage m) const noexcept { return bind_[static_cast<std::size_t>(m)]; }

 private:
  void count(RomMessage m, can::E2eStatus s) noexcept;
  bool apply(RomMessage m, const can::CanFrame& f, can::E2eStatus s, RomTable& table) noexcept;

  can::Codec codec_;
  std::array<RomBinding, rom_message_count> bind_{};
  std::array<can::E2eChecker, rom_message_count> checker_;
  std::array<RomMessageCounts, rom_message_count> counts_{};
  std::vector<can::SignalValue> values_;
  std::uint64_t other_frames_ = 0;
};

}  // namespace dl::rom

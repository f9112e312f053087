// e2e.hpp — CRC-8 SAE J1850 and an AUTOSAR E2E profile-1-style alive counter + CRC.
//
// Design note. The CRC is AUTOSAR's Crc_CalculateCRC8: polynomial 0x1D, initial value 0xFF,
// final XOR 0xFF, no reflection (check value: "123456789" -> 0x4B). Chained calls continue a
// CRC the way Crc_CalculateCRC8 does with IsFirstCall = FALSE (the start value is the previous
// result, the final XOR undone internally), so crc8(a ++ b) == crc8(b, crc8(a)).
//
// Protection follows E2E profile 1 with DataIDMode "both": the CRC runs over the 16-bit data id,
// LOW byte first then high byte, then over the payload bytes in order with the CRC byte itself
// left out. The data id never goes on the wire: a receiver configured with another id sees a
// CRC error, so frames of one message cannot be mistaken for another's after an id remap.
// Placement (which byte holds the CRC, which nibble the counter) is a parameter, so one routine
// serves every message of a DBC.
//
// The counter is profile 1's: 0..14, wrapping after 14; 15 is never sent. The check follows
// E2E_P01Check: crc_error leaves the state alone; the first good frame is `first`; then the
// counter delta (mod 15) decides: 0 `repeated`, 1 `ok`, 2..max_delta_counter `ok_some_lost`,
// anything larger (or a received 15) `wrong_sequence`. Only ok / ok_some_lost / first move the
// reference counter. Each check that does not accept a frame widens the tolerated delta by one
// (P1's MaxDeltaCounter increment), so the frames it rejected count as lost rather than as a
// jump; an accepted frame resets the tolerance. A sender that restarted its counter is accepted
// again once its counter comes round past the last accepted value (within 15 frames).
// Nothing here allocates; all of it is noexcept.
#pragma once

#include <cstdint>
#include <span>

namespace dl::can {

inline constexpr std::uint8_t crc8_initial = 0xFF;

// CRC-8 SAE J1850 of `bytes`; `previous` continues an earlier result (chaining), as
// Crc_CalculateCRC8(data, len, previous, FALSE). Without it: a fresh CRC (IsFirstCall = TRUE).
[[nodiscard]] std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes) noexcept;
[[nodiscard]] std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes, std::uint8_t previous) noexcept;

inline constexpr std::uint8_t e2e_counter_modulo = 15;  // profile 1: counter 0..14

// Where a message keeps its CRC byte and its 4-bit counter.
struct E2eLayout {
  std::uint8_t crc_byte = 0;      // payload byte holding the CRC
  std::uint8_t counter_byte = 1;  // payload byte holding the counter
  bool counter_high_nibble = false;
};

// The CRC a frame's payload should carry (the CRC byte's current value does not matter).
[[nodiscard]] std::uint8_t e2e_crc(std::uint16_t data_id, std::span<const std::uint8_t> payload,
                                   std::uint8_t crc_byte) noexcept;

// Writes `counter` (taken mod 15) and then the CRC into `payload`. False (payload untouched)
// when the layout's bytes lie outside it or coincide.
bool e2e_protect(std::uint16_t data_id, const E2eLayout& layout, std::uint8_t counter,
                 std::span<std::uint8_t> payload) noexcept;

[[nodiscard]] std::uint8_t e2e_counter(const E2eLayout& layout, std::span<const std::uint8_t> payload) noexcept;

// Sender side: the next counter of one data id.
struct E2eSender {
  std::uint8_t next_counter = 0;
  // Protects the payload with the current counter and advances it; false as e2e_protect.
  bool protect(std::uint16_t data_id, const E2eLayout& layout, std::span<std::uint8_t> payload) noexcept;
};

enum class E2eStatus : std::uint8_t {
  ok,              // counter advanced by exactly one
  first,           // first good frame since reset: nothing to compare with
  repeated,        // same counter as the last accepted frame (stale or duplicated)
  ok_some_lost,    // counter advanced by 2..max_delta_counter: frames were lost in between
  wrong_sequence,  // counter jumped further (or went back), or is the unused value 15
  crc_error,       // CRC mismatch (corrupt, or another data id); the state is left alone
};

[[nodiscard]] const char* to_string(E2eStatus s) noexcept;
// True for the statuses whose data a receiver may use (ok, first, ok_some_lost).
[[nodiscard]] constexpr bool usable(E2eStatus s) noexcept {
  return s == E2eStatus::ok || s == E2eStatus::first || s == E2eStatus::ok_some_lost;
}

// Receiver side, one per data id.
class E2eChecker {
 public:
  // max_delta_counter: largest accepted counter step (1..14; values outside are clamped).
  E2eChecker() noexcept { configure(2); }
  explicit E2eChecker(std::uint8_t max_delta_counter) noexcept { configure(max_delta_counter); }
  void configure(std::uint8_t max_delta_counter) noexcept;
  void reset() noexcept;
  E2eStatus check(std::uint16_t data_id, const E2eLayout& layout, std::span<const std::uint8_t> payload) noexcept;
  [[nodiscard]] std::uint8_t last_counter() const noexcept { return last_counter_; }

 private:
  std::uint8_t max_delta_init_ = 2;
  std::uint8_t max_delta_ = 2;
  std::uint8_t last_counter_ = 0;
  bool waiting_first_ = true;
};

}  // namespace dl::can

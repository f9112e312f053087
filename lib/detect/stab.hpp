// stab.hpp — Eq. 8's stab rule and the numbering of triggers.
//
// Design note. A rise cannot be called a TI until `sb_max_s` has passed without a fall: a fall
// within that time makes the two one throttle stab (SB) stamped at the rise. So a rise is
// *pending* until it is settled (a TI), turned into an SB by a fall, or dropped at the end of the
// input. The rule only numbers triggers (1, 2, ... in trigger order) and decides; the detector
// applies the decision to the rise's capture, found by its number.
#pragma once

#include <cstdint>

namespace dl::detect {

class StabRule {
 public:
  void configure(double sb_max_s) noexcept;
  // A rise at t_ns (call settle(t_ns) first): the number of the new pending rise.
  [[nodiscard]] std::uint64_t rise(std::int64_t t_ns) noexcept;
  // A fall at t_ns: the number of the pending rise it makes an SB, or 0 when it is a TO.
  [[nodiscard]] std::uint64_t stab(std::int64_t t_ns) noexcept;
  // The number of a TO (after settle(t_ns)).
  [[nodiscard]] std::uint64_t number() noexcept { return next_id_++; }
  // The number of the pending rise settled as a TI by now_ns (its sb_max_s has passed), or 0.
  [[nodiscard]] std::uint64_t settle(std::int64_t now_ns) noexcept;
  // End of input: the number of the pending rise that cannot be classified any more, or 0.
  [[nodiscard]] std::uint64_t drop() noexcept;
  // A new time segment (after drop()): nothing pending; the numbering goes on.
  void restart() noexcept { pending_ = false; }

 private:
  std::int64_t sb_max_ns_ = 0;
  bool pending_ = false;
  std::int64_t pending_ns_ = 0;
  std::uint64_t pending_id_ = 0;
  std::uint64_t next_id_ = 1;
};

}  // namespace dl::detect

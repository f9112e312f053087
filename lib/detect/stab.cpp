#include "detect/stab.hpp"

#include "detect/detector_config.hpp"

namespace dl::detect {

void StabRule::configure(double sb_max_s) noexcept {
  sb_max_ns_ = duration_ns(sb_max_s);
  pending_ = false;
  pending_ns_ = 0;
  pending_id_ = 0;
  next_id_ = 1;
}

std::uint64_t StabRule::rise(std::int64_t t_ns) noexcept {
  pending_ = true;
  pending_ns_ = t_ns;
  pending_id_ = next_id_++;
  return pending_id_;
}

std::uint64_t StabRule::stab(std::int64_t t_ns) noexcept {
  if (!pending_ || t_ns - pending_ns_ >= sb_max_ns_) return 0;
  pending_ = false;
  return pending_id_;
}

std::uint64_t StabRule::settle(std::int64_t now_ns) noexcept {
  if (!pending_ || now_ns - pending_ns_ < sb_max_ns_) return 0;
  pending_ = false;
  return pending_id_;
}

std::uint64_t StabRule::drop() noexcept {
  if (!pending_) return 0;
  pending_ = false;
  return pending_id_;
}

}  // namespace dl::detect

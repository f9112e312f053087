// can_frame.hpp — the CAN / CAN FD frame as a plain value type.
//
// Design note. Every stage of drivelined (log reader, SocketCAN reader, ring, decoder, publisher)
// passes frames by value, so CanFrame is trivially copyable and fixed-size: 64 payload bytes, the
// largest CAN FD frame, plus a 64-bit timestamp. The identifier is stored without flag bits; the
// frame kind (extended, remote, error, FD) and the FD bit flags live in `flags`. `len` is the byte
// count (0..8 classic, one of the FD steps 0..8,12,16,20,24,32,48,64 for FD). Classic frames may
// carry a raw DLC of 9..15 (`len8_dlc`, candump's `_9`..`_F`), which the kernel reports as
// len == 8 plus the code; we keep it so a log round-trips byte for byte.
#pragma once

#include <array>
#include <cstdint>
#include <span>

namespace dl::can {

enum FrameFlag : std::uint8_t {
  flag_extended = 1U << 0,  // 29-bit identifier
  flag_remote = 1U << 1,    // RTR (classic only)
  flag_error = 1U << 2,     // error frame; `id` holds the CAN_ERR_* class bits
  flag_fd = 1U << 3,        // CAN FD frame
  flag_brs = 1U << 4,       // FD bit-rate switch
  flag_esi = 1U << 5,       // FD error state indicator
  flag_fdf = 1U << 6,       // FD frame whose flags carried CANFD_FDF (newer kernels set it)
};

inline constexpr std::uint32_t max_standard_id = 0x7FFU;
inline constexpr std::uint32_t max_extended_id = 0x1FFFFFFFU;
inline constexpr std::size_t max_classic_len = 8;
inline constexpr std::size_t max_fd_len = 64;

struct CanFrame {
  std::int64_t timestamp_ns = 0;  // kernel receive time or log time, ns since the Unix epoch
  std::uint32_t id = 0;           // 11- or 29-bit identifier (error class bits for error frames)
  std::uint8_t flags = 0;         // FrameFlag bits
  std::uint8_t len = 0;           // payload bytes; for remote frames the requested length
  std::uint8_t len8_dlc = 0;      // classic frames with len 8 only: raw DLC 9..15, else 0
  std::uint8_t channel = 0;       // index of the interface name (see CandumpReader::interfaces)
  std::array<std::uint8_t, max_fd_len> data{};

  [[nodiscard]] constexpr bool is_extended() const noexcept { return (flags & flag_extended) != 0; }
  [[nodiscard]] constexpr bool is_remote() const noexcept { return (flags & flag_remote) != 0; }
  [[nodiscard]] constexpr bool is_error() const noexcept { return (flags & flag_error) != 0; }
  [[nodiscard]] constexpr bool is_fd() const noexcept { return (flags & flag_fd) != 0; }
  [[nodiscard]] std::span<const std::uint8_t> payload() const noexcept { return {data.data(), len}; }

  friend bool operator==(const CanFrame&, const CanFrame&) = default;
};

// CAN FD DLC code (0..15) <-> byte length. len_to_fd_dlc rounds a length up to the next FD step.
[[nodiscard]] constexpr std::uint8_t fd_dlc_to_len(std::uint8_t dlc) noexcept {
  constexpr std::array<std::uint8_t, 16> table{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  return table[dlc & 0x0FU];
}
[[nodiscard]] constexpr std::uint8_t len_to_fd_dlc(std::size_t len) noexcept {
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    if (fd_dlc_to_len(dlc) >= len) return dlc;
  }
  return 15;
}
// True for the byte counts a CAN FD frame can carry (0..8, 12, 16, 20, 24, 32, 48, 64).
[[nodiscard]] constexpr bool is_valid_fd_len(std::size_t len) noexcept {
  return len <= max_fd_len && fd_dlc_to_len(len_to_fd_dlc(len)) == len;
}

}  // namespace dl::can

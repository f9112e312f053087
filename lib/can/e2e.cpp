// e2e.cpp — CRC-8 SAE J1850 and the profile-1-style counter check (see e2e.hpp).
#include "can/e2e.hpp"

#include <array>

namespace dl::can {
namespace {

constexpr std::uint8_t polynomial = 0x1D;
constexpr std::uint8_t final_xor = 0xFF;

constexpr std::array<std::uint8_t, 256> make_table() noexcept {
  std::array<std::uint8_t, 256> table{};
  for (unsigned i = 0; i < 256; ++i) {
    auto crc = static_cast<std::uint8_t>(i);
    for (int bit = 0; bit < 8; ++bit) {
      crc = static_cast<std::uint8_t>((crc & 0x80U) != 0 ? (crc << 1U) ^ polynomial : crc << 1U);
    }
    table[i] = crc;
  }
  return table;
}
constexpr std::array<std::uint8_t, 256> table = make_table();

// The raw register update, without initial value or final XOR.
std::uint8_t update(std::uint8_t reg, std::span<const std::uint8_t> bytes) noexcept {
  for (const std::uint8_t b : bytes) reg = table[static_cast<std::uint8_t>(reg ^ b)];
  return reg;
}

bool layout_fits(const E2eLayout& layout, std::size_t size) noexcept {
  return layout.crc_byte < size && layout.counter_byte < size && layout.crc_byte != layout.counter_byte;
}

}  // namespace

std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes) noexcept {
  return static_cast<std::uint8_t>(update(crc8_initial, bytes) ^ final_xor);
}

std::uint8_t crc8_sae_j1850(std::span<const std::uint8_t> bytes, std::uint8_t previous) noexcept {
  return static_cast<std::uint8_t>(update(static_cast<std::uint8_t>(previous ^ final_xor), bytes) ^ final_xor);
}

std::uint8_t e2e_crc(std::uint16_t data_id, std::span<const std::uint8_t> payload, std::uint8_t crc_byte) noexcept {
  const std::array<std::uint8_t, 2> id{static_cast<std::uint8_t>(data_id & 0xFFU),
                                       static_cast<std::uint8_t>(data_id >> 8U)};
  std::uint8_t reg = update(crc8_initial, id);
  if (crc_byte < payload.size()) {
    reg = update(reg, payload.first(crc_byte));
    reg = update(reg, payload.subspan(crc_byte + 1U));
  } else {
    reg = update(reg, payload);
  }
  return static_cast<std::uint8_t>(reg ^ final_xor);
}

std::uint8_t e2e_counter(const E2eLayout& layout, std::span<const std::uint8_t> payload) noexcept {
  if (layout.counter_byte >= payload.size()) return 0;
  const std::uint8_t b = payload[layout.counter_byte];
  return static_cast<std::uint8_t>(layout.counter_high_nibble ? b >> 4U : b & 0x0FU);
}

bool e2e_protect(std::uint16_t data_id, const E2eLayout& layout, std::uint8_t counter,
                 std::span<std::uint8_t> payload) noexcept {
  if (!layout_fits(layout, payload.size())) return false;
  const auto c = static_cast<std::uint8_t>(counter % e2e_counter_modulo);
  std::uint8_t& b = payload[layout.counter_byte];
  b = layout.counter_high_nibble ? static_cast<std::uint8_t>((b & 0x0FU) | (static_cast<unsigned>(c) << 4U))
                                 : static_cast<std::uint8_t>((b & 0xF0U) | c);
  payload[layout.crc_byte] = e2e_crc(data_id, payload, layout.crc_byte);
  return true;
}

bool E2eSender::protect(std::uint16_t data_id, const E2eLayout& layout, std::span<std::uint8_t> payload) noexcept {
  if (!e2e_protect(data_id, layout, next_counter, payload)) return false;
  next_counter = static_cast<std::uint8_t>((next_counter + 1U) % e2e_counter_modulo);
  return true;
}

const char* to_string(E2eStatus s) noexcept {
  switch (s) {
    case E2eStatus::ok:
      return "ok";
    case E2eStatus::first:
      return "first";
    case E2eStatus::repeated:
      return "repeated";
    case E2eStatus::ok_some_lost:
      return "ok_some_lost";
    case E2eStatus::wrong_sequence:
      return "wrong_sequence";
    case E2eStatus::crc_error:
      return "crc_error";
  }
  return "?";
}

void E2eChecker::configure(std::uint8_t max_delta_counter) noexcept {
  max_delta_init_ = max_delta_counter < 1 ? 1 : (max_delta_counter > 14 ? 14 : max_delta_counter);
  reset();
}

void E2eChecker::reset() noexcept {
  max_delta_ = max_delta_init_;
  last_counter_ = 0;
  waiting_first_ = true;
}

E2eStatus E2eChecker::check(std::uint16_t data_id, const E2eLayout& layout,
                            std::span<const std::uint8_t> payload) noexcept {
  if (!layout_fits(layout, payload.size()) || payload[layout.crc_byte] != e2e_crc(data_id, payload, layout.crc_byte))
    return E2eStatus::crc_error;
  const std::uint8_t counter = e2e_counter(layout, payload);
  if (waiting_first_ && counter < e2e_counter_modulo) {
    waiting_first_ = false;
    last_counter_ = counter;
    max_delta_ = max_delta_init_;
    return E2eStatus::first;
  }
  const auto delta = static_cast<unsigned>((counter + e2e_counter_modulo - last_counter_) % e2e_counter_modulo);
  E2eStatus status = E2eStatus::wrong_sequence;
  if (counter >= e2e_counter_modulo) {
    status = E2eStatus::wrong_sequence;
  } else if (delta == 0) {
    status = E2eStatus::repeated;
  } else if (delta == 1) {
    status = E2eStatus::ok;
  } else if (delta <= max_delta_) {
    status = E2eStatus::ok_some_lost;
  }
  if (usable(status)) {
    last_counter_ = counter;
    max_delta_ = max_delta_init_;
  } else if (max_delta_ < e2e_counter_modulo - 1) {
    ++max_delta_;
  }
  return status;
}

}  // namespace dl::can

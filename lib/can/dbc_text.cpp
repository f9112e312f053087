// dbc_text.cpp — text normalisation for DBC files: UTF-8 stays, anything else is CP1252.
//
// CANdb++ writes files in the Windows code page (CP1252, Latin-1 for printable characters);
// opendbc and newer tools write UTF-8. A file is taken as UTF-8 only if every byte sequence is
// well-formed (no overlongs, no surrogates, nothing past U+10FFFF); one bad sequence means the
// whole file is read as CP1252, which is what the writing tool must have used.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "can/dbc.hpp"

namespace dl::can {
namespace {

// Length of the well-formed UTF-8 sequence starting at s[i], or 0 if it is malformed.
std::size_t utf8_sequence_length(std::string_view s, std::size_t i) noexcept {
  const auto byte = [&](std::size_t k) { return static_cast<std::uint8_t>(s[k]); };
  const std::uint8_t b0 = byte(i);
  if (b0 < 0x80U) return 1;
  std::size_t n = 0;
  std::uint8_t lo = 0x80U;
  std::uint8_t hi = 0xBFU;
  if (b0 >= 0xC2U && b0 <= 0xDFU) {
    n = 2;
  } else if (b0 >= 0xE0U && b0 <= 0xEFU) {
    n = 3;
    if (b0 == 0xE0U) lo = 0xA0U;  // no overlongs
    if (b0 == 0xEDU) hi = 0x9FU;  // no surrogates
  } else if (b0 >= 0xF0U && b0 <= 0xF4U) {
    n = 4;
    if (b0 == 0xF0U) lo = 0x90U;
    if (b0 == 0xF4U) hi = 0x8FU;  // nothing past U+10FFFF
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    if (byte(i + k) < 0x80U || byte(i + k) > 0xBFU) return 0;
  }
  return n;
}

bool is_valid_utf8(std::string_view s) noexcept {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = utf8_sequence_length(s, i);
    if (n == 0) return false;
    i += n;
  }
  return true;
}

// CP1252 0x80..0x9F; the five undefined codes map to the C1 control of the same value, as
// Windows' MultiByteToWideChar does.
constexpr std::array<char16_t, 32> cp1252_high{0x20AC, 0x0081, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021,
                                               0x02C6, 0x2030, 0x0160, 0x2039, 0x0152, 0x008D, 0x017D, 0x008F,
                                               0x0090, 0x2018, 0x2019, 0x201C, 0x201D, 0x2022, 0x2013, 0x2014,
                                               0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0x009D, 0x017E, 0x0178};

void append_utf8(std::string& out, char32_t cp) {
  if (cp < 0x80) {
    out.push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out.push_back(static_cast<char>(0xC0U | (cp >> 6U)));
    out.push_back(static_cast<char>(0x80U | (cp & 0x3FU)));
  } else {
    out.push_back(static_cast<char>(0xE0U | (cp >> 12U)));
    out.push_back(static_cast<char>(0x80U | ((cp >> 6U) & 0x3FU)));
    out.push_back(static_cast<char>(0x80U | (cp & 0x3FU)));
  }
}

}  // namespace

std::string dbc_text_to_utf8(std::string_view bytes, bool& converted) {
  converted = false;
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);
  if (is_valid_utf8(bytes)) return std::string(bytes);
  converted = true;
  std::string out;
  out.reserve(bytes.size() + bytes.size() / 8);
  for (const char c : bytes) {
    const auto b = static_cast<std::uint8_t>(c);
    if (b < 0x80U) {
      out.push_back(c);
    } else if (b < 0xA0U) {
      append_utf8(out, cp1252_high[b - 0x80U]);
    } else {
      append_utf8(out, b);
    }
  }
  return out;
}

}  // namespace dl::can

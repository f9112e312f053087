// text_format.hpp — "{}"-style message formatting for the detect/estimate configuration errors.
//
// The library does not link fmt (only the tools do), and these messages are built at
// configuration time only, so a small ostream-based formatter is enough: each "{}" takes the next
// argument (numbers with up to 12 significant digits), "{{" and "}}" are literal braces.
#pragma once

#include <array>
#include <sstream>
#include <string>
#include <string_view>

namespace dl::detect {

template <class... Args>
[[nodiscard]] std::string text_format(std::string_view pattern, const Args&... args) {
  std::array<std::string, sizeof...(Args)> parts{};
  std::size_t k = 0;
  const auto put = [&](const auto& v) {
    std::ostringstream os;
    os.precision(12);
    os << v;
    parts[k++] = os.str();
  };
  (put(args), ...);
  std::string out;
  std::size_t next = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const char c = pattern[i];
    if ((c == '{' || c == '}') && i + 1 < pattern.size() && pattern[i + 1] == c) {
      out += c;
      ++i;
    } else if (c == '{' && i + 1 < pattern.size() && pattern[i + 1] == '}') {
      if (next < parts.size()) out += parts[next++];
      ++i;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace dl::detect

// fuzz_candump.cpp — libFuzzer target for the candump -l line parser and formatter.
// Property checked beyond "no crash": any line that parses formats to a line that parses to
// the same frame (format is the parser's inverse on everything the parser accepts).
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "can/candump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  while (start <= input.size()) {
    std::size_t end = input.find('\n', start);
    if (end == std::string_view::npos) end = input.size();
    const std::string_view line = input.substr(start, end - start);
    dl::can::CandumpLine parsed;
    if (dl::can::parse_candump_line(line, parsed) == nullptr) {
      parsed.frame.timestamp_ns -= parsed.frame.timestamp_ns % 1000;  // the writer keeps microseconds
      char buf[dl::can::max_candump_line];
      const std::size_t n = dl::can::format_candump_line(parsed.frame, parsed.iface, buf);
      dl::can::CandumpLine again;
      if (dl::can::parse_candump_line({buf, n}, again) != nullptr || !(again.frame == parsed.frame)) std::abort();
    }
    start = end + 1;
  }
  return 0;
}

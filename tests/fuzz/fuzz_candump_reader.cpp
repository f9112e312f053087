// fuzz_candump_reader.cpp — libFuzzer target for the streaming candump reader: line framing
// across refills and the xz / gzip decoders, on arbitrary bytes.
// Properties beyond "no crash, no hang": every diagnostic is counted; on input that is not
// compressed, the frames and the lines reported are exactly those of a plain split on '\n'
// (see reference()), so no byte is lost at a buffer refill.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "can/candump.hpp"
#include "can/decompress.hpp"

namespace {

struct Outcome {
  std::vector<std::int64_t> frame_times_ns;
  std::vector<std::uint64_t> error_lines;
};

bool printable(std::string_view name) {
  for (const char c : name) {
    if (c <= ' ' || c >= 127) return false;
  }
  return true;
}

// Split on '\n': a line over max_candump_line (a CR before the newline not counted) is
// malformed; else the parser decides, with interface names of printable ASCII only.
Outcome reference(std::string_view text) {
  Outcome o;
  std::uint64_t line_no = 0;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::size_t content = line.size() - (line.back() == '\r' ? 1U : 0U);
    dl::can::CandumpLine p;
    if (content > dl::can::max_candump_line || dl::can::parse_candump_line(line, p) != nullptr || !printable(p.iface)) {
      o.error_lines.push_back(line_no);
    } else {
      o.frame_times_ns.push_back(p.frame.timestamp_ns);
    }
  }
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const int fd = ::memfd_create("fuzz_candump_reader", 0);
  if (fd < 0 || ::ftruncate(fd, 0) != 0 || ::pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) std::abort();
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  // The smallest chunk puts a refill inside most lines.
  dl::can::CandumpReader reader("/proc/self/fd/" + std::to_string(fd), 0);
  Outcome got;
  reader.on_diagnostic([&](const dl::can::LogDiagnostic& d) { got.error_lines.push_back(d.line); });
  dl::can::CanFrame f;
  while (reader.next(f)) got.frame_times_ns.push_back(f.timestamp_ns);
  if (reader.error_count() != got.error_lines.size() || reader.frame_count() != got.frame_times_ns.size()) std::abort();
  if (dl::can::sniff_compression(input) != dl::can::Compression::none) return 0;
  // Interfaces past max_interfaces are the one rule the plain split does not know.
  if (reader.interfaces().size() >= dl::can::max_interfaces) return 0;
  const Outcome want = reference(input);
  if (got.frame_times_ns != want.frame_times_ns || got.error_lines != want.error_lines) std::abort();
  return 0;
}

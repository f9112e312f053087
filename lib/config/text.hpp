// text.hpp — reading a whole file and writing a number, for configuration and diagnostics.
//
// Design note. Loaders (analyzer and twin YAML, scenarios, DBC files) read their input whole and
// then parse it, so they share one reader that reports why a file could not be read instead of
// each opening streams its own way. Numbers written into messages and generated files use the
// shortest text that reads back to the same double (std::to_chars), so a written file loads back
// bit for bit. No YAML here: lib/can uses this header.
#pragma once

#include <string>

namespace dl::config {

struct FileText {
  std::string text;
  std::string error;  // empty when the whole file was read; else "cannot open: <strerror>" or "read error: ..."
  [[nodiscard]] bool ok() const noexcept { return error.empty(); }
};

[[nodiscard]] FileText read_file(const std::string& path);

// Shortest round-trip decimal text of v ("0.1", "1e-06", "inf").
[[nodiscard]] std::string format_number(double v);

}  // namespace dl::config

// args.hpp — argument checks shared by every `driveline` verb. A bad argument is a usage error
// (exit_usage) whose message names the option and says what is wrong, decided at parse time so
// no verb runs on a value it silently replaced. Numbers must be finite and inside a stated range
// (CLI::Range alone lets NaN through: every comparison with NaN is false). Paths: `-` means
// standard input where a file is read and standard output where one is written; a directory is
// never a file.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

namespace dl::cli {

// A finite real in [lo, hi].
inline CLI::Validator finite_range(double lo, double hi) {
  const std::string range = fmt::format("[{}, {}]", lo, hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (!std::isfinite(v)) return "'" + text + "' is not finite; expected a number in " + range;
        if (v < lo || v > hi) return "'" + text + "' is out of range " + range;
        return {};
      },
      "FLOAT in " + range);
}

// An integer in [lo, hi] (checked before CLI11 converts it, so "-1" never wraps to a size_t).
inline CLI::Validator integer_range(long long lo, long long hi) {
  const std::string range = fmt::format("[{}, {}]", lo, hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        long long v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not an integer";
        if (v < lo || v > hi) return "'" + text + "' is out of range " + range;
        return {};
      },
      "INT in " + range);
}

// A file to read: it must exist and not be a directory; `-` (standard input) if dash_ok.
inline std::string input_file_problem(const std::string& path, bool dash_ok) {
  if (path.empty()) return "empty file name";
  if (path == "-") return dash_ok ? std::string() : std::string("'-' (standard input) is not accepted here");
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) return path + ": no such file";
  if (std::filesystem::is_directory(st)) return path + ": is a directory, not a file";
  return {};
}

inline CLI::Validator input_file(bool dash_ok) {
  return CLI::Validator([dash_ok](std::string& path) { return input_file_problem(path, dash_ok); },
                        dash_ok ? "FILE or -" : "FILE");
}

// A file to write (`-` is standard output): not empty, not a directory.
inline CLI::Validator output_file() {
  return CLI::Validator(
      [](std::string& path) -> std::string {
        if (path.empty()) return "empty file name";
        if (path != "-" && std::filesystem::is_directory(path)) return path + ": is a directory, not a file";
        return {};
      },
      "FILE or -");
}

// A SocketCAN interface name as a candump log carries it: 1..15 characters (IFNAMSIZ - 1), no
// space, control character, '/', ':', '(' or ')' (the log's separators and what the kernel refuses).
inline CLI::Validator interface_name() {
  return CLI::Validator(
      [](std::string& name) -> std::string {
        if (name.empty()) return "empty interface name";
        if (name.size() > 15) return "'" + name + "' is longer than 15 characters";
        for (const char c : name) {
          const auto u = static_cast<unsigned char>(c);
          if (u <= 0x20U || u >= 0x7FU || c == '/' || c == ':' || c == '(' || c == ')' || c == '#')
            return fmt::format("'{}' holds character 0x{:02X}, not allowed in an interface name", name, u);
        }
        return {};
      },
      "IFACE");
}

// Opens a file to write, `-` meaning standard output (never closed by close_output).
inline std::FILE* open_output(const std::string& path) { return path == "-" ? stdout : std::fopen(path.c_str(), "w"); }
inline bool close_output(std::FILE* f) {
  if (f == stdout) return std::fflush(f) == 0;
  return std::fclose(f) == 0;
}
// Writes text to path (`-`: standard output); false if it could not be written.
inline bool write_output(const std::string& path, std::string_view text) {
  std::FILE* f = open_output(path);
  if (f == nullptr) return false;
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  return close_output(f) && wrote;
}

}  // namespace dl::cli

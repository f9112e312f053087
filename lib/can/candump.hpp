// candump.hpp — reading and writing `candump -l` log files.
//
// Design note. The format is can-utils' (lib.c, candump -l / canplayer), one frame a line:
//
//   (1700000000.123456) can0 123#DEADBEEF        classic, 11-bit id, 4 bytes
//   (1700000000.123456) can0 12345678#00         classic, 29-bit id (always 8 hex digits)
//   (1700000000.123456) can0 123#R               remote frame, no length
//   (1700000000.123456) can0 123#R5              remote frame requesting 5 bytes
//   (1700000000.123456) can0 123#1122334455667788_E   classic 8 bytes with raw DLC 14
//   (1700000000.123456) can0 123##1DEADBEEF      CAN FD, flags nibble 1 = BRS (2 = ESI)
//   (1700000000.123456) can0 20000080#0000000000000000   error frame (CAN_ERR_FLAG set in id)
//
// Timestamps: the reader takes 1..9 fraction digits; the writer prints seconds unpadded and six
// fraction digits (canplayer reads the fraction as microseconds), which equals candump's own
// `%010lu.%06lu` for every epoch time. An optional direction suffix ` R` / ` T` (candump -x) is
// accepted and not kept.
//
// The reader streams through a fixed buffer, so memory stays constant on multi-GB files. xz and
// gzip logs are decompressed as they are read, told by their first bytes and not by their name,
// so standard input may be compressed too (can/decompress.hpp). Nothing is lost silently: every
// byte of input becomes a frame, a blank line, or sits in a line reported as malformed with
// file:line and what was wrong (a line longer than max_candump_line wherever the buffer's
// refills fall, NUL or control bytes with their column, a last line without a newline like any
// other). A malformed line never stops the reader; the frames around it still read. A read or
// decompression error (a truncated or corrupt .xz / .gz) ends the log: the frames before it are
// delivered, then it is reported, naming the compressed byte, on the line it cut off. The writer
// prints exactly what candump -l prints, so write(read(x)) == x for any log candump made.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "can/can_frame.hpp"

namespace dl::can {

// Longest line we accept: timestamp, interface, 8-digit id, "##F" and 128 hex digits, plus slack.
inline constexpr std::size_t max_candump_line = 512;
// Interfaces we track per file; frames on more distinct interfaces are errors.
inline constexpr std::size_t max_interfaces = 255;
// Bytes the reader takes from the file (or the decompressor) at a time.
inline constexpr std::size_t default_candump_chunk = 1U << 20;

class Decompressor;

struct CandumpLine {
  CanFrame frame;
  std::string_view iface;  // points into the parsed line
};

// Parses one line (no trailing newline; a trailing '\r' is accepted). Returns nullptr on success,
// else a static message naming what was wrong. No allocation. The interface name is only
// delimited here; CandumpReader checks each new name once (printable ASCII).
[[nodiscard]] const char* parse_candump_line(std::string_view line, CandumpLine& out) noexcept;

// Formats one frame as candump -l does, without the newline, into `buf` (>= max_candump_line).
// Returns the number of characters written.
std::size_t format_candump_line(const CanFrame& frame, std::string_view iface, char* buf) noexcept;
[[nodiscard]] std::string format_candump_line(const CanFrame& frame, std::string_view iface);

struct LogDiagnostic {
  std::string file;
  std::uint64_t line = 0;
  std::string message;
  [[nodiscard]] std::string to_string() const;  // "file:line: message"
};

class CandumpReader {
 public:
  // Opens `path` ("-" reads standard input); nothing is read before the first next(). Throws
  // std::runtime_error naming the file and the errno text when it cannot be opened. `chunk_bytes`
  // (at least 4 × max_candump_line) is what one read takes; smaller only to test refills.
  explicit CandumpReader(const std::string& path, std::size_t chunk_bytes = default_candump_chunk);
  ~CandumpReader();
  CandumpReader(const CandumpReader&) = delete;
  CandumpReader& operator=(const CandumpReader&) = delete;

  // Reads the next frame; false at end of file. Malformed lines and a read or decompression
  // error are counted in error_count(); each is passed to the diagnostic handler (default: keep
  // the first 100 in diagnostics()).
  bool next(CanFrame& out);

  void on_diagnostic(std::function<void(const LogDiagnostic&)> handler) { handler_ = std::move(handler); }
  [[nodiscard]] const std::vector<LogDiagnostic>& diagnostics() const noexcept { return diagnostics_; }
  [[nodiscard]] std::uint64_t error_count() const noexcept { return error_count_; }
  [[nodiscard]] std::uint64_t frame_count() const noexcept { return frame_count_; }
  [[nodiscard]] std::uint64_t line_number() const noexcept { return line_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  // Interface names in order of first appearance; CanFrame::channel indexes this.
  [[nodiscard]] const std::vector<std::string>& interfaces() const noexcept { return interfaces_; }

 private:
  bool read_line(std::string_view& line);
  void skip_overlong();
  bool finish_input();
  void refill();
  std::size_t read_input(char* dst, std::size_t capacity);
  std::size_t start_input(char* dst, std::size_t got, std::size_t capacity);
  void report(std::uint64_t line, std::string message);
  const char* channel_of(std::string_view iface, std::uint8_t& channel);

  std::string path_;
  std::FILE* file_ = nullptr;
  bool owns_file_ = false;
  std::unique_ptr<Decompressor> decompressor_;  // set by the first read when the bytes say so
  bool started_ = false;                        // the first bytes were looked at
  std::vector<char> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
  std::string input_error_;  // a read or decompression error, reported once the lines before it are
  bool skipping_ = false;    // inside a line longer than max_candump_line, reading to its newline
  std::uint64_t overlong_chars_ = 0;
  bool overlong_nul_ = false;
  bool overlong_cr_ = false;
  std::uint64_t line_ = 0;
  std::uint64_t error_count_ = 0;
  std::uint64_t frame_count_ = 0;
  std::vector<std::string> interfaces_;
  std::vector<LogDiagnostic> diagnostics_;
  std::function<void(const LogDiagnostic&)> handler_;
};

class CandumpWriter {
 public:
  // Opens `path` for writing ("-" writes standard output). Throws std::runtime_error on failure.
  explicit CandumpWriter(const std::string& path);
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;

  void write(const CanFrame& frame, std::string_view iface);
  // Flushes and closes; throws std::runtime_error naming the file if a write failed.
  void close();
  [[nodiscard]] std::uint64_t frame_count() const noexcept { return frame_count_; }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  bool owns_file_ = false;
  std::uint64_t frame_count_ = 0;
};

}  // namespace dl::can

// candump.cpp — the candump -l line parser, formatter and the streaming reader / writer.
#include "can/candump.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "can/decompress.hpp"

namespace dl::can {
namespace {

// Hex digit value, or -1. A table keeps the per-character cost to one load.
constexpr std::array<std::int8_t, 256> make_hex_table() {
  std::array<std::int8_t, 256> t{};
  for (auto& v : t) v = -1;
  for (int c = '0'; c <= '9'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - '0');
  for (int c = 'A'; c <= 'F'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 'A' + 10);
  for (int c = 'a'; c <= 'f'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 'a' + 10);
  return t;
}
constexpr auto hex_table = make_hex_table();

int hex_value(char c) noexcept { return hex_table[static_cast<unsigned char>(c)]; }

constexpr std::uint32_t can_err_flag = 0x20000000U;  // CAN_ERR_FLAG in linux/can.h
constexpr std::uint32_t can_err_mask = 0x1FFFFFFFU;

// "(seconds.fraction)" -> ns since the epoch. Advances `pos` past the closing parenthesis.
const char* parse_timestamp(std::string_view line, std::size_t& pos, std::int64_t& ns) noexcept {
  if (line.empty() || line[0] != '(') return "expected '(' opening the timestamp";
  pos = 1;
  std::int64_t seconds = 0;
  std::size_t digits = 0;
  // The ns count must fit an int64_t: seconds up to 9223372035 (year 2262).
  constexpr std::int64_t max_seconds = 9'223'372'035;
  while (pos < line.size() && line[pos] >= '0' && line[pos] <= '9') {
    seconds = seconds * 10 + (line[pos++] - '0');
    if (++digits > 10 || seconds > max_seconds) return "timestamp seconds out of range";
  }
  if (digits == 0) return "expected digits of the timestamp seconds";
  if (pos >= line.size() || line[pos] != '.') return "expected '.' in the timestamp";
  ++pos;
  std::int64_t fraction = 0;
  std::size_t fraction_digits = 0;
  while (pos < line.size() && line[pos] >= '0' && line[pos] <= '9') {
    if (++fraction_digits > 9) return "timestamp has more than 9 fraction digits";
    fraction = fraction * 10 + (line[pos++] - '0');
  }
  if (fraction_digits == 0) return "expected digits of the timestamp fraction";
  if (pos >= line.size() || line[pos] != ')') return "expected ')' closing the timestamp";
  ++pos;
  for (std::size_t i = fraction_digits; i < 9; ++i) fraction *= 10;
  ns = seconds * 1'000'000'000 + fraction;
  return nullptr;
}

const char* parse_iface(std::string_view line, std::size_t& pos, std::string_view& iface) noexcept {
  if (pos >= line.size() || line[pos] != ' ') return "expected a space after the timestamp";
  ++pos;
  const std::size_t start = pos;
  while (pos < line.size() && line[pos] != ' ') ++pos;
  if (pos == start) return "expected an interface name";
  if (pos - start > 31) return "interface name longer than 31 characters";
  iface = line.substr(start, pos - start);
  if (pos >= line.size()) return "expected a space and a frame after the interface name";
  ++pos;
  return nullptr;
}

// "ID#" -> id and kind. 3 digits: 11-bit; 8 digits: 29-bit, or an error frame with CAN_ERR_FLAG.
const char* parse_id(std::string_view text, std::size_t& pos, CanFrame& f) noexcept {
  const std::size_t start = pos;
  std::uint32_t id = 0;
  while (pos < text.size() && text[pos] != '#') {
    const int v = hex_value(text[pos]);
    if (v < 0) return "expected a hex digit in the CAN id";
    if (pos - start >= 8) return "CAN id longer than 8 hex digits";
    id = (id << 4) | static_cast<std::uint32_t>(v);
    ++pos;
  }
  if (pos >= text.size()) return "expected '#' after the CAN id";
  const std::size_t digits = pos - start;
  ++pos;  // '#'
  if (digits == 3) {
    if (id > max_standard_id) return "11-bit CAN id above 7FF";
    f.id = id;
  } else if (digits == 8) {
    if ((id & can_err_flag) != 0) {
      f.flags |= flag_error;
      f.id = id & can_err_mask;
    } else if (id > max_extended_id) {
      return "29-bit CAN id has flag bits above bit 28 set";
    } else {
      f.flags |= flag_extended;
      f.id = id;
    }
  } else {
    return "CAN id must have 3 (11-bit) or 8 (29-bit) hex digits";
  }
  return nullptr;
}

// Hex bytes, '.' allowed between bytes as cansend allows. Stops at the end or at '_'.
const char* parse_data(std::string_view text, std::size_t& pos, CanFrame& f, std::size_t max_len) noexcept {
  std::size_t len = 0;
  while (pos < text.size() && text[pos] != '_') {
    if (text[pos] == '.') {
      ++pos;
      continue;
    }
    const int hi = hex_value(text[pos]);
    if (hi < 0) return "expected a hex digit in the data";
    if (pos + 1 >= text.size()) return "odd number of hex digits in the data";
    const int lo = hex_value(text[pos + 1]);
    if (lo < 0) return "expected a hex digit in the data";
    if (len >= max_len)
      return max_len == max_classic_len ? "classic CAN data longer than 8 bytes" : "CAN FD data longer than 64 bytes";
    f.data[len++] = static_cast<std::uint8_t>((hi << 4) | lo);
    pos += 2;
  }
  f.len = static_cast<std::uint8_t>(len);
  return nullptr;
}

// Optional "_X": raw DLC 9..15 of a classic 8-byte frame.
const char* parse_len8_dlc(std::string_view text, std::size_t& pos, CanFrame& f) noexcept {
  if (pos >= text.size()) return nullptr;
  if (text[pos] != '_') return "unexpected character after the data";
  if (f.len != max_classic_len) return "raw DLC '_X' is only allowed on 8-byte frames";
  if (pos + 2 != text.size()) return "expected one hex digit after '_'";
  const int dlc = hex_value(text[pos + 1]);
  if (dlc < 9) return "raw DLC after '_' must be 9..F";
  f.len8_dlc = static_cast<std::uint8_t>(dlc);
  pos += 2;
  return nullptr;
}

const char* parse_remote(std::string_view text, std::size_t& pos, CanFrame& f) noexcept {
  f.flags |= flag_remote;
  ++pos;  // 'R'
  if (pos < text.size() && text[pos] != '_') {
    const int len = hex_value(text[pos]);
    if (len < 0 || len > 8) return "remote frame length after 'R' must be 0..8";
    f.len = static_cast<std::uint8_t>(len);
    ++pos;
  }
  return parse_len8_dlc(text, pos, f);
}

const char* parse_frame(std::string_view text, CanFrame& f) noexcept {
  std::size_t pos = 0;
  if (const char* e = parse_id(text, pos, f)) return e;
  if (pos < text.size() && text[pos] == '#') {  // CAN FD: '#', flags nibble, data
    if (f.is_error()) return "error frames cannot be CAN FD";
    ++pos;
    const int fd_flags = pos < text.size() ? hex_value(text[pos]) : -1;
    if (fd_flags < 0) return "expected the CAN FD flags hex digit after '##'";
    if ((fd_flags & ~0x7) != 0) return "unknown CAN FD flag bits (known: 1 BRS, 2 ESI, 4 FDF)";
    ++pos;
    f.flags |= flag_fd;
    if ((fd_flags & 0x1) != 0) f.flags |= flag_brs;
    if ((fd_flags & 0x2) != 0) f.flags |= flag_esi;
    if ((fd_flags & 0x4) != 0) f.flags |= flag_fdf;
    if (const char* e = parse_data(text, pos, f, max_fd_len)) return e;
    if (pos != text.size()) return "unexpected character after the CAN FD data";
    if (!is_valid_fd_len(f.len)) return "CAN FD data length is not a valid FD length (0-8,12,16,20,24,32,48,64)";
    return nullptr;
  }
  if (pos < text.size() && (text[pos] == 'R' || text[pos] == 'r')) {
    if (f.is_error()) return "error frames cannot be remote frames";
    return parse_remote(text, pos, f);
  }
  if (const char* e = parse_data(text, pos, f, max_classic_len)) return e;
  return parse_len8_dlc(text, pos, f);
}

char* put_hex(char* out, std::uint32_t value, int digits) noexcept {
  static constexpr char hex[] = "0123456789ABCDEF";
  for (int i = digits - 1; i >= 0; --i) {
    out[i] = hex[value & 0xFU];
    value >>= 4;
  }
  return out + digits;
}

char* put_decimal(char* out, std::uint64_t value, int min_digits) noexcept {
  char tmp[24];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0);
  while (n < min_digits) tmp[n++] = '0';
  while (n > 0) *out++ = tmp[--n];
  return out;
}

}  // namespace

const char* parse_candump_line(std::string_view line, CandumpLine& out) noexcept {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  out = CandumpLine{};
  std::size_t pos = 0;
  if (const char* e = parse_timestamp(line, pos, out.frame.timestamp_ns)) return e;
  if (const char* e = parse_iface(line, pos, out.iface)) return e;
  std::string_view text = line.substr(pos);
  const std::size_t space = text.find(' ');
  if (space != std::string_view::npos) {
    const std::string_view suffix = text.substr(space);
    if (suffix != " R" && suffix != " T") return "unexpected text after the frame";
    text = text.substr(0, space);
  }
  return parse_frame(text, out.frame);
}

std::size_t format_candump_line(const CanFrame& f, std::string_view iface, char* buf) noexcept {
  char* p = buf;
  *p++ = '(';
  const auto ns = static_cast<std::uint64_t>(std::max<std::int64_t>(f.timestamp_ns, 0));
  p = put_decimal(p, ns / 1'000'000'000U, 1);
  *p++ = '.';
  p = put_decimal(p, (ns % 1'000'000'000U) / 1000U, 6);
  *p++ = ')';
  *p++ = ' ';
  const std::size_t iface_len = std::min<std::size_t>(iface.size(), 31);
  std::memcpy(p, iface.data(), iface_len);
  p += iface_len;
  *p++ = ' ';
  if (f.is_error()) {
    p = put_hex(p, (f.id & can_err_mask) | can_err_flag, 8);
  } else if (f.is_extended()) {
    p = put_hex(p, f.id & max_extended_id, 8);
  } else {
    p = put_hex(p, f.id & max_standard_id, 3);
  }
  *p++ = '#';
  const std::size_t max_len = f.is_fd() ? max_fd_len : max_classic_len;
  const std::size_t len = std::min<std::size_t>(f.len, max_len);
  if (f.is_fd()) {
    *p++ = '#';
    const unsigned nibble = ((f.flags & flag_brs) != 0 ? 1U : 0U) | ((f.flags & flag_esi) != 0 ? 2U : 0U) |
                            ((f.flags & flag_fdf) != 0 ? 4U : 0U);
    p = put_hex(p, nibble, 1);
  } else if (f.is_remote()) {
    *p++ = 'R';
    if (len != 0) p = put_hex(p, static_cast<std::uint32_t>(len), 1);
    if (len == max_classic_len && f.len8_dlc > 8) {
      *p++ = '_';
      p = put_hex(p, f.len8_dlc, 1);
    }
    return static_cast<std::size_t>(p - buf);
  }
  for (std::size_t i = 0; i < len; ++i) p = put_hex(p, f.data[i], 2);
  if (!f.is_fd() && len == max_classic_len && f.len8_dlc > 8 && f.len8_dlc <= 15) {
    *p++ = '_';
    p = put_hex(p, f.len8_dlc, 1);
  }
  return static_cast<std::size_t>(p - buf);
}

std::string format_candump_line(const CanFrame& frame, std::string_view iface) {
  char buf[max_candump_line];
  return {buf, format_candump_line(frame, iface, buf)};
}

std::string LogDiagnostic::to_string() const { return file + ":" + std::to_string(line) + ": " + message; }

// ---- reader -------------------------------------------------------------------------------------

namespace {
constexpr std::size_t kept_diagnostics = 100;
// A legal line and its "\r\n" fit in this many bytes: a newline is looked for no further, and a
// window without one starts an overlong line, wherever the buffer's refills fall.
constexpr std::size_t line_window = max_candump_line + 2;
constexpr std::size_t min_chunk = 4 * max_candump_line;
constexpr const char* ends_log = "; nothing after this point is read";

// A line's length without the '\r' of a CR-LF ending.
std::size_t content_length(std::string_view line) noexcept {
  return line.size() - (!line.empty() && line.back() == '\r' ? 1U : 0U);
}

std::string overlong_message(std::uint64_t chars, bool has_nul) {
  std::string m = "line of " + std::to_string(chars) + " characters is longer than " +
                  std::to_string(max_candump_line) + " characters";
  return has_nul ? m + " (NUL bytes: binary data)" : m;
}

// The parser's message, unless the line holds a byte no text log has: then that byte and its
// column, which says more about a damaged or binary file than "expected '('".
std::string malformed_message(std::string_view line, const char* error) {
  line = line.substr(0, content_length(line));
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (c == 0) return "NUL byte at column " + std::to_string(i + 1) + " (binary data)";
    if (c < 0x20 || c == 0x7F) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(c));
      return std::string("control byte ") + hex + " at column " + std::to_string(i + 1) + " (binary data)";
    }
  }
  return error;
}
}  // namespace

CandumpReader::CandumpReader(const std::string& path, std::size_t chunk_bytes)
    : path_(path), buffer_(std::max(chunk_bytes, min_chunk) + max_candump_line) {
  if (path == "-") {
    file_ = stdin;
    path_ = "<stdin>";
  } else {
    file_ = std::fopen(path.c_str(), "rb");
    if (file_ == nullptr) throw std::runtime_error(path + ": cannot open: " + std::strerror(errno));
    owns_file_ = true;
  }
}

CandumpReader::~CandumpReader() {
  if (owns_file_ && file_ != nullptr) std::fclose(file_);
}

// Yields the next line (without '\n'). A line longer than max_candump_line is reported and
// skipped whole; a line cut off by a read or decompression error is not parsed.
bool CandumpReader::read_line(std::string_view& line) {
  for (;;) {
    if (skipping_) {
      skip_overlong();
      continue;
    }
    const char* start = buffer_.data() + begin_;
    const std::size_t avail = end_ - begin_;
    const auto* nl = static_cast<const char*>(std::memchr(start, '\n', std::min(avail, line_window)));
    if (nl != nullptr) {  // the common case first: a plain log costs what it did before
      const auto len = static_cast<std::size_t>(nl - start);
      begin_ += len + 1;
      ++line_;
      line = {start, len};
      if (len <= max_candump_line || content_length(line) <= max_candump_line) return true;
      report(line_, overlong_message(content_length(line), std::memchr(start, 0, len) != nullptr));
      continue;
    }
    if (avail >= line_window) {
      skipping_ = true;
      overlong_chars_ = 0;
      overlong_nul_ = false;
      continue;
    }
    if (!eof_) {
      refill();
      continue;
    }
    if (avail == 0 || !input_error_.empty()) return finish_input();
    begin_ = end_;  // the last line, without a newline
    ++line_;
    line = {start, avail};
    if (content_length(line) <= max_candump_line) return true;
    report(line_, overlong_message(content_length(line), std::memchr(start, 0, avail) != nullptr));
  }
}

// Consumes the rest of an overlong line, across refills, and reports it once its end is seen.
void CandumpReader::skip_overlong() {
  const char* start = buffer_.data() + begin_;
  const std::size_t avail = end_ - begin_;
  const auto* nl = static_cast<const char*>(std::memchr(start, '\n', avail));
  const std::size_t len = nl != nullptr ? static_cast<std::size_t>(nl - start) : avail;
  overlong_chars_ += len;
  overlong_nul_ = overlong_nul_ || std::memchr(start, 0, len) != nullptr;
  if (len != 0) overlong_cr_ = start[len - 1] == '\r';
  begin_ += len;
  if (nl == nullptr && !eof_) {
    refill();
    return;
  }
  if (nl != nullptr) ++begin_;
  skipping_ = false;
  ++line_;
  report(line_, overlong_message(overlong_chars_ - (overlong_cr_ ? 1U : 0U), overlong_nul_));
}

// At the end of the input: a read or decompression error is reported, once, on the line it cut
// off (whose bytes are not parsed: a cut line can look valid and be wrong) or the next one.
bool CandumpReader::finish_input() {
  if (input_error_.empty()) return false;
  const bool cut = begin_ != end_;
  begin_ = end_;
  if (cut) ++line_;
  report(cut ? line_ : line_ + 1, input_error_);
  input_error_.clear();
  return false;
}

// Keeps the unread tail at the front and appends what the input gives; eof_ when it gives nothing.
void CandumpReader::refill() {
  std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
  end_ -= begin_;
  begin_ = 0;
  const std::size_t got = read_input(buffer_.data() + end_, buffer_.size() - end_);
  end_ += got;
  eof_ = got == 0;
}

std::size_t CandumpReader::read_input(char* dst, std::size_t capacity) {
  if (decompressor_) {
    const std::size_t got = decompressor_->read(dst, capacity);
    if (got == 0 && !decompressor_->error().empty()) input_error_ = decompressor_->error() + ends_log;
    return got;
  }
  const std::size_t got = std::fread(dst, 1, capacity, file_);
  if (got == 0 && std::ferror(file_) != 0) input_error_ = std::string("read error: ") + std::strerror(errno) + ends_log;
  if (started_) return got;
  started_ = true;
  return start_input(dst, got, capacity);
}

// The first bytes say whether the log is compressed: if so they become the decompressor's
// input and what it decodes takes their place. Returns the log bytes now at `dst`.
std::size_t CandumpReader::start_input(char* dst, std::size_t got, std::size_t capacity) {
  const Compression kind = sniff_compression({dst, got});
  if (kind == Compression::none) return got;
  if (!is_readable(kind)) {
    input_error_ = std::string(compression_name(kind)) +
                   "-compressed log: only xz and gzip are decompressed; decompress it first and read standard input";
    return 0;
  }
  decompressor_ = std::make_unique<Decompressor>(kind, file_, std::string_view(dst, got), buffer_.size());
  return read_input(dst, capacity);
}

void CandumpReader::report(std::uint64_t line, std::string message) {
  ++error_count_;
  LogDiagnostic d{path_, line, std::move(message)};
  if (handler_) {
    handler_(d);
  } else if (diagnostics_.size() < kept_diagnostics) {
    diagnostics_.push_back(std::move(d));
  }
}

// The channel index of `iface`, added on first sight; nullptr, or what is wrong with the name.
const char* CandumpReader::channel_of(std::string_view iface, std::uint8_t& channel) {
  for (std::size_t i = 0; i < interfaces_.size(); ++i) {
    if (interfaces_[i] == iface) {
      channel = static_cast<std::uint8_t>(i);
      return nullptr;
    }
  }
  // Checked once per name rather than per frame in the parser, where it would cost every line:
  // printable ASCII only, a byte outside it is damage or binary data, never an interface.
  for (const char c : iface) {
    if (static_cast<std::uint8_t>(c - '!') > '~' - '!') return "interface name has a byte that is not printable ASCII";
  }
  static const std::string too_many = "more than " + std::to_string(max_interfaces) + " distinct interface names";
  if (interfaces_.size() >= max_interfaces) return too_many.c_str();
  interfaces_.emplace_back(iface);
  channel = static_cast<std::uint8_t>(interfaces_.size() - 1);
  return nullptr;
}

bool CandumpReader::next(CanFrame& out) {
  std::string_view line;
  while (read_line(line)) {
    if (line.empty() || (line.size() == 1 && line[0] == '\r')) continue;  // blank lines are harmless
    CandumpLine parsed;
    if (const char* error = parse_candump_line(line, parsed)) {
      report(line_, malformed_message(line, error));
      continue;
    }
    if (const char* error = channel_of(parsed.iface, parsed.frame.channel)) {
      report(line_, malformed_message(line, error));
      continue;
    }
    out = parsed.frame;
    ++frame_count_;
    return true;
  }
  return false;
}

// ---- writer -------------------------------------------------------------------------------------

CandumpWriter::CandumpWriter(const std::string& path) : path_(path) {
  if (path == "-") {
    file_ = stdout;
    path_ = "<stdout>";
  } else {
    file_ = std::fopen(path.c_str(), "wb");
    if (file_ == nullptr) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
    owns_file_ = true;
  }
}

CandumpWriter::~CandumpWriter() {
  if (file_ == nullptr) return;
  if (owns_file_) {
    std::fclose(file_);
  } else {
    std::fflush(file_);
  }
}

void CandumpWriter::write(const CanFrame& frame, std::string_view iface) {
  char buf[max_candump_line + 1];
  const std::size_t n = format_candump_line(frame, iface, buf);
  buf[n] = '\n';
  if (std::fwrite(buf, 1, n + 1, file_) != n + 1) {
    throw std::runtime_error(path_ + ": write failed: " + std::strerror(errno));
  }
  ++frame_count_;
}

void CandumpWriter::close() {
  if (file_ == nullptr) return;
  const bool flushed = std::fflush(file_) == 0;
  const int saved = errno;
  const bool closed = owns_file_ ? std::fclose(file_) == 0 : true;
  file_ = nullptr;
  if (!flushed || !closed) throw std::runtime_error(path_ + ": write failed: " + std::strerror(saved));
}

}  // namespace dl::can

#include "rom/rom_state.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <iterator>
#include <stdexcept>

#include <fmt/format.h>

namespace dl::rom {
namespace {

constexpr std::int64_t max_written_unix_s = 253402300799;  // 9999-12-31T23:59:59Z

std::uint32_t crc32_of(std::string_view s) noexcept {
  // zlib takes uInt lengths: feed it in pieces so a file over 4 GiB cannot wrap the count.
  uLong crc = crc32(0L, Z_NULL, 0);
  while (!s.empty()) {
    const std::size_t n = std::min<std::size_t>(s.size(), 1U << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(s.data()), static_cast<uInt>(n));
    s.remove_prefix(n);
  }
  return static_cast<std::uint32_t>(crc);
}

const char* event_name(estimate::EventKind k) noexcept { return k == estimate::EventKind::tip_in ? "ti" : "to"; }
const char* lockup_name(estimate::Lockup l) noexcept { return l == estimate::Lockup::locked ? "locked" : "open"; }

void append_entry(std::string& out, const RomEntry& e) {
  if (e.kind == EntryKind::shuffle) {
    fmt::format_to(std::back_inserter(out), "shuffle {} {} {} {} {} {}\n", e.gear, event_name(e.event),
                   lockup_name(e.lockup), e.freq_hz, e.zeta, e.amplitude);
  } else {
    fmt::format_to(std::back_inserter(out), "lash {} {} {} {} {}\n", e.gear, e.lash_deg, e.sigma_deg,
                   e.k_drive_nm_per_deg, e.k_coast_nm_per_deg);
  }
}

// Splits on single spaces into out; returns the field count, out.size() + 1 when there are more.
std::size_t split(std::string_view line, std::span<std::string_view> out) noexcept {
  std::size_t n = 0;
  for (;;) {
    const std::size_t sp = line.find(' ');
    if (n == out.size()) return out.size() + 1;
    out[n++] = line.substr(0, sp);
    if (sp == std::string_view::npos) return n;
    line.remove_prefix(sp + 1);
  }
}

template <class T>
bool number(std::string_view s, T& out) noexcept {
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc{} && end == s.data() + s.size();
}

// The state of one parse: the lines and where the failure is.
struct Parser {
  std::string_view text;
  std::string_view origin;
  RomStateParse out;

  bool fail(StateError e, std::uint64_t line, std::string_view what) {
    out.error = e;
    out.line = line;
    out.message = fmt::format("{}:{}: {}", origin, line, what);
    out.entries.clear();
    return false;
  }
};

bool parse_magic(Parser& p, std::string_view line1) {
  const std::string prefix = std::string(state_magic) + " ";
  if (line1.substr(0, prefix.size()) != prefix)
    return p.fail(StateError::bad_magic, 1,
                  fmt::format("not a drivelined state file (line 1 is not '{} <version>')", state_magic));
  unsigned version = 0;
  if (!number(line1.substr(prefix.size()), version))
    return p.fail(StateError::bad_magic, 1, "not a drivelined state file (bad version number on line 1)");
  if (version != state_version)
    return p.fail(
        StateError::unsupported_version, 1,
        fmt::format("state format version {} is not supported (this build reads {})", version, state_version));
  return true;
}

// Finds the checksum line (the last line) and checks it; `body` becomes everything before it.
bool check_crc(Parser& p, std::string_view& body, std::uint64_t& crc_line) {
  const std::string_view t = p.text;
  crc_line = static_cast<std::uint64_t>(std::count(t.begin(), t.end(), '\n'));
  if (t.empty() || t.back() != '\n')
    return p.fail(StateError::truncated, crc_line + 1, "truncated: the file does not end with its checksum line");
  const std::size_t start = t.find_last_of('\n', t.size() - 2);
  const std::size_t begin = start == std::string_view::npos ? 0 : start + 1;
  const std::string_view last = t.substr(begin, t.size() - 1 - begin);
  if (last.substr(0, 6) != "crc32 ")
    return p.fail(StateError::truncated, crc_line, "truncated: no checksum line at the end of the file");
  const std::string_view hex = last.substr(6);
  std::uint32_t said = 0;
  const bool lower =
      std::all_of(hex.begin(), hex.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
  if (hex.size() != 8 || !lower || std::from_chars(hex.data(), hex.data() + 8, said, 16).ptr != hex.data() + 8)
    return p.fail(StateError::bad_field, crc_line, "bad checksum line (want 'crc32' and 8 lowercase hex digits)");
  body = t.substr(0, begin);
  const std::uint32_t actual = crc32_of(body);
  if (actual != said)
    return p.fail(StateError::checksum_mismatch, crc_line,
                  fmt::format("checksum mismatch (file says {:08x}, its content gives {:08x}): the file is corrupt",
                              said, actual));
  return true;
}

bool parse_header(Parser& p, std::span<const std::string_view> lines, std::string_view expected) {
  std::array<std::string_view, 4> f{};
  if (lines.size() < 4) return p.fail(StateError::bad_field, lines.size() + 1, "header incomplete");
  const std::size_t n = split(lines[1], f);
  std::int64_t t = 0;
  if (n != 3 || f[0] != "written" || !number(f[1], t) || t < 0 || t > max_written_unix_s || f[2] != utc_iso8601(t))
    return p.fail(StateError::bad_field, 2, "bad 'written <unix seconds> <ISO 8601 UTC>' line");
  p.out.header.written_unix_s = t;
  const std::string_view fp_key = "fingerprint ";
  if (lines[2].substr(0, fp_key.size()) != fp_key || !valid_fingerprint(lines[2].substr(fp_key.size())))
    return p.fail(StateError::bad_field, 3, "bad 'fingerprint <printable text>' line");
  p.out.header.fingerprint = std::string(lines[2].substr(fp_key.size()));
  if (p.out.header.fingerprint != expected)
    return p.fail(StateError::fingerprint_mismatch, 3,
                  fmt::format("learned on another vehicle: fingerprint '{}', this configuration's '{}'",
                              p.out.header.fingerprint, expected));
  return true;
}

bool parse_entry(Parser& p, std::string_view line, std::uint64_t line_no, RomEntry& e) {
  std::array<std::string_view, 7> f{};
  const std::size_t n = split(line, f);
  const bool shuffle = f[0] == "shuffle" && n == 7;
  const bool lash = f[0] == "lash" && n == 6;
  if (!shuffle && !lash)
    return p.fail(StateError::bad_field, line_no,
                  "bad entry (want 'shuffle <gear> ti|to locked|open <freq_hz> <zeta> <amplitude>' or "
                  "'lash <gear> <lash_deg> <sigma_deg> <k_drive_nm_per_deg> <k_coast_nm_per_deg>')");
  e.kind = shuffle ? EntryKind::shuffle : EntryKind::lash;
  bool ok = number(f[1], e.gear);
  if (shuffle) {
    ok = ok && (f[2] == "ti" || f[2] == "to") && (f[3] == "locked" || f[3] == "open");
    e.event = f[2] == "ti" ? estimate::EventKind::tip_in : estimate::EventKind::tip_out;
    e.lockup = f[3] == "locked" ? estimate::Lockup::locked : estimate::Lockup::open;
    ok = ok && number(f[4], e.freq_hz) && number(f[5], e.zeta) && number(f[6], e.amplitude);
  } else {
    ok = ok && number(f[2], e.lash_deg) && number(f[3], e.sigma_deg) && number(f[4], e.k_drive_nm_per_deg) &&
         number(f[5], e.k_coast_nm_per_deg);
  }
  if (!ok) return p.fail(StateError::bad_field, line_no, fmt::format("bad field in {} entry", f[0]));
  if (!persistable(e))
    return p.fail(StateError::out_of_range, line_no,
                  fmt::format("{} entry out of range (gear 1..{}, finite numbers)", f[0], config::max_gears));
  return true;
}

bool parse_all(Parser& p, std::string_view expected_fingerprint) {
  if (!parse_magic(p, p.text.substr(0, p.text.find('\n')))) return false;
  std::string_view body;
  std::uint64_t crc_line = 0;
  if (!check_crc(p, body, crc_line)) return false;
  std::vector<std::string_view> lines;
  for (std::size_t at = 0; at < body.size();) {
    const std::size_t nl = body.find('\n', at);  // body ends with a newline: never npos
    lines.push_back(body.substr(at, nl - at));
    at = nl + 1;
  }
  if (!parse_header(p, lines, expected_fingerprint)) return false;
  std::uint64_t count = 0;
  if (lines[3].substr(0, 8) != "entries " || !number(lines[3].substr(8), count))
    return p.fail(StateError::bad_field, 4, "bad 'entries <count>' line");
  if (count != lines.size() - 4)
    return p.fail(StateError::bad_field, crc_line,
                  fmt::format("the entries line says {}, the file holds {}", count, lines.size() - 4));
  p.out.entries.resize(lines.size() - 4);
  for (std::size_t i = 4; i < lines.size(); ++i)
    if (!parse_entry(p, lines[i], i + 1, p.out.entries[i - 4])) return false;
  return true;
}

}  // namespace

const char* to_string(StateError e) noexcept {
  switch (e) {
    case StateError::none:
      return "none";
    case StateError::bad_magic:
      return "bad_magic";
    case StateError::unsupported_version:
      return "unsupported_version";
    case StateError::truncated:
      return "truncated";
    case StateError::checksum_mismatch:
      return "checksum_mismatch";
    case StateError::bad_field:
      return "bad_field";
    case StateError::fingerprint_mismatch:
      return "fingerprint_mismatch";
    case StateError::out_of_range:
      return "out_of_range";
  }
  return "unknown";
}

bool valid_fingerprint(std::string_view s) noexcept {
  return !s.empty() && s.size() <= max_fingerprint_chars &&
         std::all_of(s.begin(), s.end(), [](char c) { return c >= ' ' && c <= '~'; });
}

std::string utc_iso8601(std::int64_t unix_s) {
  // Days to civil date: H. Hinnant's days_from_civil inverse (exact for the proleptic calendar).
  unix_s = std::clamp<std::int64_t>(unix_s, 0, max_written_unix_s);
  const std::int64_t z = unix_s / 86400 + 719468, secs = unix_s % 86400;
  const std::int64_t era = z / 146097, doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100), mp = (5 * doy + 2) / 153;
  const std::int64_t d = doy - (153 * mp + 2) / 5 + 1, m = mp < 10 ? mp + 3 : mp - 9;
  const std::int64_t y = yoe + era * 400 + (m <= 2 ? 1 : 0);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", y, m, d, secs / 3600, secs / 60 % 60, secs % 60);
}

std::string format_rom_state(const RomStateHeader& header, std::span<const RomEntry> entries) {
  if (!valid_fingerprint(header.fingerprint))
    throw std::invalid_argument("state file: the vehicle fingerprint must be 1..1024 printable ASCII characters");
  if (header.written_unix_s < 0 || header.written_unix_s > max_written_unix_s)
    throw std::invalid_argument("state file: written time out of range");
  std::string out;
  out.reserve(128 + header.fingerprint.size() + entries.size() * 96);
  fmt::format_to(std::back_inserter(out), "{} {}\nwritten {} {}\nfingerprint {}\nentries {}\n", state_magic,
                 state_version, header.written_unix_s, utc_iso8601(header.written_unix_s), header.fingerprint,
                 entries.size());
  for (const RomEntry& e : entries) {
    if (!persistable(e)) throw std::invalid_argument("state file: an entry out of range cannot be persisted");
    append_entry(out, e);
  }
  fmt::format_to(std::back_inserter(out), "crc32 {:08x}\n", crc32_of(out));
  return out;
}

RomStateParse parse_rom_state(std::string_view text, std::string_view origin, std::string_view expected_fingerprint) {
  Parser p{text, origin, {}};
  (void)parse_all(p, expected_fingerprint);
  return std::move(p.out);
}

}  // namespace dl::rom

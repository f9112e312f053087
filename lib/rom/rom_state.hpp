// rom_state.hpp — the daemon's state file as text: format and parse, no I/O.
//
// Design note. The file holds the ROM store's inputs (rom_entry.hpp), never its statistics, so a
// change of estimate/stats needs no format change. It is text a person can read and diff:
//
//   drivelined-state 1
//   written 1700000000 2023-11-14T22:13:20Z
//   fingerprint gears=4.696,2.985,...;final_drive=3.55
//   entries 2
//   shuffle 3 ti locked 4.8399999999999997 0.123 35.5
//   lash 3 2.5 0.41 118.2 86
//   crc32 1a2b3c4d
//
// Line 1 is the magic and the format version; `written` the caller's UTC time (seconds and the
// same instant in ISO 8601); `fingerprint` a string the caller derives from the vehicle (gear
// ratios, final drive), so a file learned on another vehicle or gearbox is refused; `entries`
// the count of the entry lines that follow, in the order the store received them (shuffle:
// gear, ti|to, locked|open, freq_hz, zeta, amplitude; lash: gear, lash_deg, sigma_deg,
// k_drive_nm_per_deg, k_coast_nm_per_deg). Numbers are printed shortest-round-trip, so parse
// gives back the very doubles. The last line is zlib's CRC-32 (8 lowercase hex digits) of every
// byte before it, and the file ends with its newline: a file cut anywhere lacks it.
//
// parse_rom_state trusts nothing: it checks, in this order, the magic, the version, that the
// checksum line is there (else "truncated"), the checksum, then every field, the fingerprint and
// the ranges (rom::persistable). Any failure returns no entries and a message naming
// origin:line and what is wrong. It never throws on any input (fuzz_rom_state) beyond
// std::bad_alloc.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rom/rom_entry.hpp"

namespace dl::rom {

inline constexpr std::string_view state_magic = "drivelined-state";
inline constexpr unsigned state_version = 1;
inline constexpr std::size_t max_fingerprint_chars = 1024;

struct RomStateHeader {
  std::int64_t written_unix_s = 0;
  std::string fingerprint;  // printable ASCII, 1..max_fingerprint_chars (valid_fingerprint)
};

enum class StateError : std::uint8_t {
  none,
  bad_magic,             // line 1 is not "drivelined-state <version>"
  unsupported_version,   // another format version
  truncated,             // no checksum line at the end (cut short, or not ended by a newline)
  checksum_mismatch,     // the CRC-32 does not match the content
  bad_field,             // a line that does not parse (line given)
  fingerprint_mismatch,  // learned on another vehicle
  out_of_range,          // an entry no store takes (gear, non-finite number)
};
[[nodiscard]] const char* to_string(StateError e) noexcept;

struct RomStateParse {
  StateError error = StateError::none;
  std::uint64_t line = 0;  // 1-based line of the failure
  std::string message;     // "origin:line: what"; empty when ok
  RomStateHeader header;
  std::vector<RomEntry> entries;  // empty unless ok
  [[nodiscard]] bool ok() const noexcept { return error == StateError::none; }
};

// Printable ASCII (space to '~'), non-empty, at most max_fingerprint_chars.
[[nodiscard]] bool valid_fingerprint(std::string_view s) noexcept;

// The file's text. Throws std::invalid_argument for an invalid fingerprint or an entry that is
// not persistable (the journal refuses those, so its entries always format).
[[nodiscard]] std::string format_rom_state(const RomStateHeader& header, std::span<const RomEntry> entries);

[[nodiscard]] RomStateParse parse_rom_state(std::string_view text, std::string_view origin,
                                            std::string_view expected_fingerprint);

// "2023-11-14T22:13:20Z" (proleptic Gregorian, UTC); pure, no clock.
[[nodiscard]] std::string utc_iso8601(std::int64_t unix_s);

}  // namespace dl::rom

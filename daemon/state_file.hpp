// state_file.hpp — the daemon's state file on disk: written so a power cut leaves the old or
// the new file, never a torn one; loaded so a bad file is never trusted.
//
// Design note. The text is rom_state.hpp's (magic, version, fingerprint, entries, CRC-32). The
// writer is the classic sequence (as in SQLite's and systemd's atomic writes): write everything
// to `<path>.tmp` in the same directory (rename is atomic only within one file system), fsync
// it, rename it over `<path>`, then fsync the directory so the rename itself is on disk. A kill
// or a power cut before the rename leaves the old file and a stale temp, which the next write
// truncates and the loader never looks at; after it, the new file. One writer per path (the
// daemon owns its StateDirectory): the temp name is fixed so stale temps cannot pile up.
//
// The loader reads `<path>` only. A file that fails any check of parse_rom_state (or is larger
// than max_bytes) is renamed to `<path>.bad-<UTC yyyymmddThhmmssZ>` (a `-2`, `-3` ... suffix if
// that exists) and reported, so it is kept for a post-mortem, never loaded again and never
// overwritten. A file that cannot be read (permissions, I/O error, not a regular file) is left
// where it is and reported as unreadable: that is not the file's fault, and the daemon should
// start empty and say so rather than move what it could not look at.
//
// Neither function throws: errors come back as text with the path, the step and the errno text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rom/rom_entry.hpp"
#include "rom/rom_state.hpp"

namespace dl::daemon {

struct StateWrite {
  bool ok = false;
  std::string error;  // "<path>: <step> failed: <errno text>" when !ok
};

// Atomically replaces `path` with `text` (see the design note).
[[nodiscard]] StateWrite write_state_file(const std::string& path, std::string_view text) noexcept;

// The temp file write_state_file uses for `path`.
[[nodiscard]] std::string state_temp_path(const std::string& path);

enum class StateLoadStatus : std::uint8_t {
  missing,     // no file: a first start
  loaded,      // every check passed: header and entries are the file's
  set_aside,   // failed a check: renamed to set_aside_path, error and message say why
  unreadable,  // could not be read (or set aside): left in place, message says why
};
[[nodiscard]] const char* to_string(StateLoadStatus s) noexcept;

struct StateLoad {
  StateLoadStatus status = StateLoadStatus::missing;
  rom::RomStateHeader header;
  std::vector<rom::RomEntry> entries;  // empty unless loaded
  rom::StateError error = rom::StateError::none;
  std::string message;  // set_aside / unreadable: a line for the log, naming the file
  std::string set_aside_path;
};

inline constexpr std::size_t default_max_state_bytes = std::size_t{64} << 20;

// Loads `path`, expecting `fingerprint`; `now_unix_s` names a set-aside file (-1: the clock).
[[nodiscard]] StateLoad load_state_file(const std::string& path, std::string_view fingerprint,
                                        std::int64_t now_unix_s = -1,
                                        std::size_t max_bytes = default_max_state_bytes) noexcept;

}  // namespace dl::daemon

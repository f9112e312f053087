#include "daemon/state_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <new>

#include <fmt/format.h>

namespace dl::daemon {
namespace {

std::string errno_text(const std::string& path, const char* step, int err) {
  return fmt::format("{}: {} failed: {}", path, step, std::strerror(err));
}

std::string directory_of(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? std::string(".") : dir;
}

// fsync of a directory: what makes a rename in it durable.
int sync_directory(const std::string& dir) noexcept {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return errno;
  const int rc = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  return rc;
}

int write_all(int fd, std::string_view text) noexcept {
  while (!text.empty()) {
    const ssize_t n = ::write(fd, text.data(), text.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    text.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

StateWrite write_file(const std::string& path, std::string_view text) {
  const std::string tmp = state_temp_path(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) return {false, errno_text(tmp, "open", errno)};
  const auto abandon = [&](const char* step, int err) {
    ::unlink(tmp.c_str());
    return StateWrite{false, errno_text(tmp, step, err)};
  };
  if (const int err = write_all(fd, text); err != 0) {
    ::close(fd);
    return abandon("write", err);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    return abandon("fsync", err);
  }
  if (::close(fd) != 0) return abandon("close", errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) return abandon("rename", errno);
  if (const int err = sync_directory(directory_of(path)); err != 0)
    return {false, errno_text(directory_of(path), "fsync of the directory", err)};
  return {true, {}};
}

// The whole file, or an errno (ENOENT: missing; EFBIG: larger than max_bytes).
int read_file(const std::string& path, std::size_t max_bytes, std::string& out) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  struct stat st {};
  int err = ::fstat(fd, &st) == 0 ? 0 : errno;
  if (err == 0 && !S_ISREG(st.st_mode)) err = EINVAL;
  if (err == 0 && static_cast<std::uint64_t>(st.st_size) > max_bytes) err = EFBIG;
  char buf[65536];
  while (err == 0) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) err = errno;
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.size() > max_bytes) err = EFBIG;  // grew while we read
  }
  ::close(fd);
  return err;
}

std::string bad_suffix(std::int64_t now_unix_s) {
  std::string iso = rom::utc_iso8601(now_unix_s);  // 2023-11-14T22:13:20Z -> 20231114T221320Z
  std::erase(iso, '-');
  std::erase(iso, ':');
  return ".bad-" + iso;
}

// Renames a failed file out of the way under a name no earlier failure holds.
StateLoad set_aside(const std::string& path, std::int64_t now_unix_s, rom::StateError error, std::string why) {
  StateLoad out;
  out.error = error;
  const std::string base = path + bad_suffix(now_unix_s < 0 ? std::time(nullptr) : now_unix_s);
  int err = EEXIST;  // what stops the search: every name taken, or the rename's errno
  for (int k = 1; k <= 1000; ++k) {
    const std::string name = k == 1 ? base : fmt::format("{}-{}", base, k);
    struct stat st {};
    if (::lstat(name.c_str(), &st) == 0) continue;
    if (::rename(path.c_str(), name.c_str()) != 0) {
      err = errno;
      break;
    }
    (void)sync_directory(directory_of(path));  // best effort: the file is out of the way either way
    out.status = StateLoadStatus::set_aside;
    out.set_aside_path = name;
    out.message = fmt::format("{}; not trusted, moved aside to {}", why, name);
    return out;
  }
  out.status = StateLoadStatus::unreadable;
  out.message = fmt::format("{}; not trusted, and could not be moved aside: {}", why, std::strerror(err));
  return out;
}

StateLoad load(const std::string& path, std::string_view fingerprint, std::int64_t now_unix_s, std::size_t max_bytes) {
  std::string text;
  const int err = read_file(path, max_bytes, text);
  if (err == ENOENT) return {};
  if (err == EFBIG)
    return set_aside(path, now_unix_s, rom::StateError::bad_field,
                     fmt::format("{}: larger than {} bytes, not a state file this daemon wrote", path, max_bytes));
  if (err != 0) {
    StateLoad out;
    out.status = StateLoadStatus::unreadable;
    out.message = errno_text(path, "read", err);
    return out;
  }
  rom::RomStateParse parsed = rom::parse_rom_state(text, path, fingerprint);
  if (!parsed.ok()) return set_aside(path, now_unix_s, parsed.error, parsed.message);
  StateLoad out;
  out.status = StateLoadStatus::loaded;
  out.header = std::move(parsed.header);
  out.entries = std::move(parsed.entries);
  return out;
}

}  // namespace

std::string state_temp_path(const std::string& path) { return path + ".tmp"; }

StateWrite write_state_file(const std::string& path, std::string_view text) noexcept {
  try {
    return write_file(path, text);
  } catch (const std::exception& e) {  // std::bad_alloc of a message or a path
    try {
      return {false, e.what()};
    } catch (...) {
      return {};
    }
  }
}

const char* to_string(StateLoadStatus s) noexcept {
  switch (s) {
    case StateLoadStatus::missing:
      return "missing";
    case StateLoadStatus::loaded:
      return "loaded";
    case StateLoadStatus::set_aside:
      return "set_aside";
    case StateLoadStatus::unreadable:
      return "unreadable";
  }
  return "unknown";
}

StateLoad load_state_file(const std::string& path, std::string_view fingerprint, std::int64_t now_unix_s,
                          std::size_t max_bytes) noexcept {
  try {
    return load(path, fingerprint, now_unix_s, max_bytes);
  } catch (const std::exception& e) {
    StateLoad out;
    out.status = StateLoadStatus::unreadable;
    try {
      out.message = path + ": " + e.what();
    } catch (...) {
    }
    return out;
  }
}

}  // namespace dl::daemon

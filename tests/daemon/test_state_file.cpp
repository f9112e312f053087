// The state file on disk (daemon/state_file.hpp): atomic replacement, a bad file set aside and
// never trusted, an unreadable one left alone, and SIGKILL at random moments of a rewrite loop
// never leaving a torn file.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon/state_file.hpp"
#include "rom/rom_state.hpp"

namespace fs = std::filesystem;
using dl::daemon::StateLoadStatus;
using dl::rom::RomEntry;

namespace {

const std::string fp = "gears=4.696,2.985,2.146;final_drive=3.55";

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("drivelined-state-test-" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  [[nodiscard]] std::string file(const std::string& name) const { return (path / name).string(); }
  [[nodiscard]] std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(path)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
};

// Entry i of the one sequence every state in these tests is a prefix of.
RomEntry entry(std::size_t i) {
  const int gear = 1 + static_cast<int>(i % 6);
  const double x = 1.0 + static_cast<double>(i) / 7.0;  // no short decimal form
  if (i % 4 == 0) return dl::rom::lash_entry(gear, x, 0.1 * x, 100.0 * x, 80.0 / x);
  return dl::rom::shuffle_entry(gear, i % 2 ? dl::estimate::EventKind::tip_in : dl::estimate::EventKind::tip_out,
                                dl::estimate::Lockup::locked, x, 0.01 * x, 3.0 * x);
}

std::vector<RomEntry> prefix(std::size_t n) {
  std::vector<RomEntry> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(entry(i));
  return out;
}

std::string state_text(std::int64_t written, std::size_t n) {
  return dl::rom::format_rom_state({written, fp}, prefix(n));
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void spill(const std::string& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

}  // namespace

TEST_CASE("state file: written atomically, loaded back exactly, no temp left", "[daemon][state]") {
  const TempDir dir;
  const std::string path = dir.file("rom.state");
  CHECK(dl::daemon::load_state_file(path, fp).status == StateLoadStatus::missing);
  for (const std::size_t n : {0U, 5U, 300U, 2U}) {
    const dl::daemon::StateWrite w =
        dl::daemon::write_state_file(path, state_text(1700000000 + static_cast<std::int64_t>(n), n));
    INFO(w.error);
    REQUIRE(w.ok);
    const dl::daemon::StateLoad l = dl::daemon::load_state_file(path, fp);
    REQUIRE(l.status == StateLoadStatus::loaded);
    CHECK(l.header.written_unix_s == 1700000000 + static_cast<std::int64_t>(n));
    CHECK(l.entries == prefix(n));
    CHECK(dir.names() == std::vector<std::string>{"rom.state"});
  }
}

TEST_CASE("state file: a write that cannot happen says where and why", "[daemon][state]") {
  const TempDir dir;
  const dl::daemon::StateWrite w = dl::daemon::write_state_file(dir.file("no/such/dir/rom.state"), "x");
  CHECK_FALSE(w.ok);
  CHECK(w.error.find("no/such/dir/rom.state.tmp: open failed: No such file or directory") != std::string::npos);
  // Renaming over a directory fails after the temp was written: the temp is removed again.
  fs::create_directories(dir.path / "rom.state" / "child");
  const dl::daemon::StateWrite r = dl::daemon::write_state_file(dir.file("rom.state"), state_text(1, 1));
  CHECK_FALSE(r.ok);
  CHECK(r.error.find("rename failed") != std::string::npos);
  CHECK_FALSE(fs::exists(dl::daemon::state_temp_path(dir.file("rom.state"))));
}

TEST_CASE("state file: a corrupt or foreign file is set aside with its reason, kept, never loaded", "[daemon][state]") {
  const TempDir dir;
  const std::string path = dir.file("rom.state");
  std::string bad = state_text(1700000000, 20);
  bad[bad.size() / 2] ^= 0x04;
  spill(path, bad);
  const std::int64_t now = 1700000000;  // 2023-11-14T22:13:20Z
  const dl::daemon::StateLoad a = dl::daemon::load_state_file(path, fp, now);
  CHECK(a.status == StateLoadStatus::set_aside);
  CHECK(a.error == dl::rom::StateError::checksum_mismatch);
  CHECK(a.entries.empty());
  CHECK(a.set_aside_path == path + ".bad-20231114T221320Z");
  CHECK(a.message.find(path + ":") == 0);
  CHECK(a.message.find("checksum mismatch") != std::string::npos);
  CHECK(a.message.find("moved aside to " + a.set_aside_path) != std::string::npos);
  CHECK(slurp(a.set_aside_path) == bad);  // kept as it was, for a post-mortem
  CHECK(dl::daemon::load_state_file(path, fp).status == StateLoadStatus::missing);

  // Another failure in the same second does not overwrite the first one kept.
  spill(path, state_text(1700000000, 3));
  const dl::daemon::StateLoad b = dl::daemon::load_state_file(path, "another vehicle", now);
  CHECK(b.status == StateLoadStatus::set_aside);
  CHECK(b.error == dl::rom::StateError::fingerprint_mismatch);
  CHECK(b.set_aside_path == path + ".bad-20231114T221320Z-2");
  CHECK(slurp(a.set_aside_path) == bad);

  // Larger than the daemon could have written: set aside without being parsed.
  spill(path, state_text(1700000000, 50));
  const dl::daemon::StateLoad c = dl::daemon::load_state_file(path, fp, now, 1000);
  CHECK(c.status == StateLoadStatus::set_aside);
  CHECK(c.message.find("larger than 1000 bytes") != std::string::npos);
  CHECK(dir.names().size() == 3);
}

TEST_CASE("state file: a path that cannot be read is reported and left where it is", "[daemon][state]") {
  const TempDir dir;
  const std::string path = dir.file("rom.state");
  fs::create_directories(path);
  const dl::daemon::StateLoad l = dl::daemon::load_state_file(path, fp);
  CHECK(l.status == StateLoadStatus::unreadable);
  CHECK(l.message.find(path + ": read failed: Invalid argument") != std::string::npos);
  CHECK(fs::is_directory(path));
}

TEST_CASE("state file: SIGKILL at random moments of a rewrite loop never leaves a torn file", "[daemon][state]") {
  const TempDir dir;
  const std::string path = dir.file("rom.state");
  // The kill window scales with what one write of the largest journal takes here (about 1 ms on
  // a quiet machine, ten times that under ASan on a loaded one): at least four writes' time, so
  // most kills come after a write completed and the loop shows progress on any machine.
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 3; ++k) REQUIRE(dl::daemon::write_state_file(path, state_text(0, 4000)).ok);
  const auto write_us =
      std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0) / 3;
  const auto window_us = static_cast<std::uint32_t>(std::max<std::int64_t>(20000, 4 * write_us.count()));
  REQUIRE(dl::daemon::write_state_file(path, state_text(0, 1)).ok);
  std::mt19937 rng(20240901);
  std::int64_t last_written = 0;
  int changed = 0, temp_left = 0;
  for (int kill_no = 0; kill_no < 50; ++kill_no) {
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
      // Rewrite forever with growing journals (1 .. ~4000 entries, ~0.4 MB), each state one
      // more `written` than the last, so the parent can tell old from new.
      for (std::int64_t v = last_written + 1;; ++v) {
        const std::size_t n = 1 + static_cast<std::size_t>(v * 37 % 4000);
        if (!dl::daemon::write_state_file(path, state_text(v, n)).ok) ::_exit(3);
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(rng() % (window_us + 1)));
    REQUIRE(::kill(child, SIGKILL) == 0);
    int status = 0;
    REQUIRE(::waitpid(child, &status, 0) == child);
    REQUIRE(WIFSIGNALED(status));  // it was still writing, not failed
    const dl::daemon::StateLoad l = dl::daemon::load_state_file(path, fp);
    INFO("kill " << kill_no << ": " << l.message);
    REQUIRE(l.status == StateLoadStatus::loaded);
    const std::int64_t v = l.header.written_unix_s;
    REQUIRE(v >= last_written);  // the old state or a newer one, never back
    REQUIRE(l.entries == prefix(v == 0 ? 1 : 1 + static_cast<std::size_t>(v * 37 % 4000)));
    changed += v != last_written;
    last_written = v;
    temp_left += fs::exists(dl::daemon::state_temp_path(path));
    for (const std::string& name : dir.names()) REQUIRE((name == "rom.state" || name == "rom.state.tmp"));
  }
  // The kills landed both between writes and inside them (a temp left behind), and the loop
  // made progress; otherwise the test proved nothing.
  CHECK(changed >= 10);
  CHECK(temp_left >= 5);
  WARN("50 kills within " << window_us << " us (one write " << write_us.count() << " us): state advanced at " << changed
                          << ", a temp file was left by " << temp_left);
}

// state_keeper.hpp — what the ROM store learned, kept across restarts: the journal of the
// entries offered to the store, loaded at start and written periodically and at shutdown.
//
// Design note. The processing thread owns the journal (append per event, no allocation). A save
// is a snapshot: the processing thread copies the journal's entries into a buffer sized once
// (capacity of the journal) and hands it to the writer thread, which formats and writes it
// (rom_state.hpp, state_file.hpp: temp, fsync, rename, fsync the directory) — the slow part,
// never on the processing thread. While a write is still running a new snapshot waits for the
// next period (counted: saves_skipped). At shutdown the last snapshot is written before exit.
// The file's fingerprint is the vehicle's gear ratios and final drive, so a state learned on
// another vehicle is set aside, not trusted.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "detect/projection.hpp"
#include "rom/rom_journal.hpp"

namespace dl::daemon {

struct StateStats {
  std::uint64_t saves = 0;
  std::uint64_t save_failures = 0;
  std::uint64_t saves_skipped = 0;  // a snapshot found the previous write still running
  std::uint64_t loaded_entries = 0;
};

// "gears=4.696,2.985,...;final_drive=3.55"
[[nodiscard]] std::string vehicle_fingerprint(const detect::DrivelineRatios& ratios);

class StateKeeper {
 public:
  StateKeeper(std::string path, std::string fingerprint);
  ~StateKeeper();  // stops the writer (a pending snapshot is written first)
  StateKeeper(const StateKeeper&) = delete;
  StateKeeper& operator=(const StateKeeper&) = delete;

  // Start-up: the entries of a valid state file (logged: loaded, missing, set aside, unreadable).
  [[nodiscard]] std::vector<rom::RomEntry> load();
  // Processing thread.
  void append(const rom::RomEntry& e) noexcept { journal_.append(e); }
  void snapshot() noexcept;  // hands the journal to the writer unless it is busy
  // Shutdown: writes the journal now, on the calling thread; false when the write failed.
  bool save_now();
  [[nodiscard]] StateStats stats() const noexcept;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  void run(const std::stop_token& stop);
  bool write(const std::vector<rom::RomEntry>& entries);

  std::string path_;
  std::string fingerprint_;
  rom::RomJournal journal_;
  std::vector<rom::RomEntry> pending_;  // the snapshot, sized once
  std::mutex mutex_;                    // writer hand-over only: try_lock on the processing side
  std::condition_variable_any wake_;
  bool ready_ = false;
  std::atomic<std::uint64_t> saves_{0}, failures_{0}, skipped_{0};
  std::uint64_t loaded_ = 0;
  std::jthread writer_;
};

}  // namespace dl::daemon

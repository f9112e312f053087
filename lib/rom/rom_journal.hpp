// rom_journal.hpp — the bounded record of what the ROM store was offered, for the state file.
//
// Design note. The daemon persists the store's inputs, not its statistics (rom_entry.hpp): every
// RomEntry the pipeline offered, replayed into a fresh store at start. The journal keeps them in
// fixed-capacity buckets, one per (gear, TI/TO, locked/open) for shuffle and one per gear for
// lash, so a gear driven for hours cannot push out what a rarely used gear learned. A full
// bucket overwrites its oldest entry (overrun_oldest, counted in overwritten()): after a restart
// the store is then rebuilt from the most recent `capacity` events of that bucket, so its
// published figures (medians, means, intervals) describe those, not every event since the first
// start. The store's own bounded histories hold 64 values (estimate/stats.hpp), so the default
// of 256 keeps four times what its intervals use.
//
// Order matters to the statistics (the warm-up screen, Welford, P²): entries come back in the
// order they were appended, across buckets, by a sequence number each slot keeps.
//
// configure() allocates; append() is noexcept and allocates nothing. Single-threaded: the owner
// appends and reads from one thread (or copies under its own lock).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "config/gears.hpp"
#include "rom/rom_entry.hpp"

namespace dl::rom {

struct RomJournalConfig {
  std::size_t shuffle_per_bucket = 256;  // entries per (gear, kind, lock-up), [1, 65536]
  std::size_t lash_per_gear = 256;       // [1, 65536]
};

class RomJournal {
 public:
  static constexpr std::size_t shuffle_buckets = static_cast<std::size_t>(config::max_gears) * 2 * 2;
  static constexpr std::size_t bucket_count = shuffle_buckets + static_cast<std::size_t>(config::max_gears);
  static constexpr std::size_t max_per_bucket = 65536;

  RomJournal() { configure({}); }
  explicit RomJournal(const RomJournalConfig& c) { configure(c); }

  // Sizes every bucket and empties the journal. Capacities outside [1, max_per_bucket] are
  // clamped into range (and reported false).
  bool configure(const RomJournalConfig& c);
  void clear() noexcept;

  // Keeps the entry, overwriting its bucket's oldest when full. False for an entry no state file
  // may hold (rom::persistable: a gear outside 1..max_gears or a non-finite number), counted in
  // refused().
  bool append(const RomEntry& e) noexcept;

  [[nodiscard]] std::size_t size() const noexcept;
  [[nodiscard]] std::uint64_t appended() const noexcept { return appended_; }
  [[nodiscard]] std::uint64_t overwritten() const noexcept { return overwritten_; }
  [[nodiscard]] std::uint64_t refused() const noexcept { return refused_; }
  [[nodiscard]] const RomJournalConfig& config() const noexcept { return config_; }

  // Calls f(const RomEntry&) for every kept entry in append order. Allocates nothing.
  template <class F>
  void for_each(F&& f) const {
    std::array<std::size_t, bucket_count> cursor{};
    for (;;) {
      const Slot* best = nullptr;
      std::size_t best_bucket = 0;
      for (std::size_t b = 0; b < bucket_count; ++b) {
        if (cursor[b] == buckets_[b].n) continue;
        const Slot& s = slot(b, cursor[b]);
        if (best == nullptr || s.seq < best->seq) {
          best = &s;
          best_bucket = b;
        }
      }
      if (best == nullptr) return;
      ++cursor[best_bucket];
      f(best->entry);
    }
  }
  [[nodiscard]] std::vector<RomEntry> entries() const;  // for_each into a vector

  // The bucket an entry goes to; bucket_count for one that is not persistable.
  [[nodiscard]] static std::size_t bucket_of(const RomEntry& e) noexcept;

 private:
  struct Slot {
    std::uint64_t seq = 0;
    RomEntry entry{};
  };
  struct Bucket {
    std::size_t offset = 0;  // first slot in slots_
    std::size_t capacity = 0;
    std::size_t n = 0;     // kept
    std::size_t next = 0;  // where the next entry goes (the oldest once full)
  };
  // The i-th oldest kept entry of bucket b.
  [[nodiscard]] const Slot& slot(std::size_t b, std::size_t i) const noexcept {
    const Bucket& k = buckets_[b];
    const std::size_t first = k.n < k.capacity ? 0 : k.next;
    return slots_[k.offset + (first + i) % k.capacity];
  }

  RomJournalConfig config_{};
  std::vector<Slot> slots_;
  std::array<Bucket, bucket_count> buckets_{};
  std::uint64_t seq_ = 0;
  std::uint64_t appended_ = 0, overwritten_ = 0, refused_ = 0;
};

}  // namespace dl::rom

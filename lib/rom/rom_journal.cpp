#include "rom/rom_journal.hpp"

#include <algorithm>

namespace dl::rom {

bool RomJournal::configure(const RomJournalConfig& c) {
  const auto clamp = [](std::size_t n) { return std::clamp<std::size_t>(n, 1, max_per_bucket); };
  config_ = {clamp(c.shuffle_per_bucket), clamp(c.lash_per_gear)};
  std::size_t offset = 0;
  for (std::size_t b = 0; b < bucket_count; ++b) {
    buckets_[b] = {};
    buckets_[b].offset = offset;
    buckets_[b].capacity = b < shuffle_buckets ? config_.shuffle_per_bucket : config_.lash_per_gear;
    offset += buckets_[b].capacity;
  }
  slots_.assign(offset, Slot{});
  clear();
  return config_.shuffle_per_bucket == c.shuffle_per_bucket && config_.lash_per_gear == c.lash_per_gear;
}

void RomJournal::clear() noexcept {
  for (Bucket& b : buckets_) b.n = b.next = 0;
  seq_ = 0;
  appended_ = overwritten_ = refused_ = 0;
}

std::size_t RomJournal::bucket_of(const RomEntry& e) noexcept {
  if (!persistable(e)) return bucket_count;
  const auto g = static_cast<std::size_t>(e.gear - 1);
  if (e.kind == EntryKind::lash) return shuffle_buckets + g;
  return (g * 2 + static_cast<std::size_t>(e.event)) * 2 + static_cast<std::size_t>(e.lockup);
}

bool RomJournal::append(const RomEntry& e) noexcept {
  const std::size_t b = bucket_of(e);
  if (b == bucket_count) {
    ++refused_;
    return false;
  }
  Bucket& k = buckets_[b];
  slots_[k.offset + k.next] = {seq_++, e};
  k.next = (k.next + 1) % k.capacity;
  if (k.n < k.capacity) {
    ++k.n;
  } else {
    ++overwritten_;
  }
  ++appended_;
  return true;
}

std::size_t RomJournal::size() const noexcept {
  std::size_t n = 0;
  for (const Bucket& b : buckets_) n += b.n;
  return n;
}

std::vector<RomEntry> RomJournal::entries() const {
  std::vector<RomEntry> out;
  out.reserve(size());
  for_each([&](const RomEntry& e) { out.push_back(e); });
  return out;
}

}  // namespace dl::rom

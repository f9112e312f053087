// state_keeper.cpp — see state_keeper.hpp for the design note.
#include "daemon/state_keeper.hpp"

#include <chrono>
#include <ctime>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "config/text.hpp"
#include "daemon/state_file.hpp"
#include "rom/rom_state.hpp"

namespace dl::daemon {

std::string vehicle_fingerprint(const detect::DrivelineRatios& ratios) {
  std::string s = "gears=";
  for (int g = 1; g <= config::max_gears; ++g) {
    const double r = ratios.gear_ratio(g);
    if (r <= 0.0) break;
    s += (g > 1 ? "," : "") + config::format_number(r);
  }
  return s + ";final_drive=" + config::format_number(ratios.final_drive);
}

StateKeeper::StateKeeper(std::string path, std::string fingerprint)
    : path_(std::move(path)), fingerprint_(std::move(fingerprint)) {
  pending_.reserve(rom::RomJournal::shuffle_buckets * journal_.config().shuffle_per_bucket +
                   static_cast<std::size_t>(config::max_gears) * journal_.config().lash_per_gear);
  writer_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

StateKeeper::~StateKeeper() {
  writer_.request_stop();
  wake_.notify_all();
}

std::vector<rom::RomEntry> StateKeeper::load() {
  StateLoad l = load_state_file(path_, fingerprint_);
  switch (l.status) {
    case StateLoadStatus::missing:
      spdlog::info("state: no {} yet, starting with an empty ROM", path_);
      break;
    case StateLoadStatus::loaded:
      spdlog::info("state: loaded {} entries from {} (written {})", l.entries.size(), path_,
                   rom::utc_iso8601(l.header.written_unix_s));
      break;
    case StateLoadStatus::set_aside:
      spdlog::warn("state: {}; starting with an empty ROM", l.message);
      break;
    case StateLoadStatus::unreadable:
      spdlog::error("state: {}; starting with an empty ROM", l.message);
      break;
  }
  for (const auto& e : l.entries) journal_.append(e);
  loaded_ = l.entries.size();
  return std::move(l.entries);
}

void StateKeeper::snapshot() noexcept {
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || ready_) {
    skipped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  pending_.clear();
  journal_.for_each([this](const rom::RomEntry& e) { pending_.push_back(e); });  // within the reserve
  ready_ = true;
  lock.unlock();
  wake_.notify_one();
}

bool StateKeeper::write(const std::vector<rom::RomEntry>& entries) {
  try {
    const auto now = std::chrono::system_clock::now();
    const rom::RomStateHeader h{std::chrono::duration_cast<std::chrono::seconds>(now.time_since_epoch()).count(),
                                fingerprint_};
    const StateWrite w = write_state_file(path_, rom::format_rom_state(h, entries));
    if (w.ok) {
      saves_.fetch_add(1, std::memory_order_relaxed);
      spdlog::debug("state: {} entries written to {}", entries.size(), path_);
      return true;
    }
    spdlog::error("state: {}", w.error);
  } catch (const std::exception& e) {
    spdlog::error("state: {}: {}", path_, e.what());
  }
  failures_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

void StateKeeper::run(const std::stop_token& stop) {
  std::vector<rom::RomEntry> writing;
  writing.reserve(pending_.capacity());
  while (true) {
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, stop, [this] { return ready_; });
      if (!ready_) return;  // stopped with nothing pending
      writing = pending_;
      ready_ = false;
    }
    write(writing);
  }
}

bool StateKeeper::save_now() {
  writer_.request_stop();
  wake_.notify_all();
  if (writer_.joinable()) writer_.join();  // a running write finishes first: no two writers
  return write(journal_.entries());
}

StateStats StateKeeper::stats() const noexcept {
  StateStats s;
  s.saves = saves_.load(std::memory_order_relaxed);
  s.save_failures = failures_.load(std::memory_order_relaxed);
  s.saves_skipped = skipped_.load(std::memory_order_relaxed);
  s.loaded_entries = loaded_;
  return s;
}

}  // namespace dl::daemon

#include "detect/capture.hpp"

#include <algorithm>

namespace dl::detect {

void CaptureRing::configure(const DetectorConfig& config, const std::array<bool, window_signal_count>& present) {
  const double fs = config.sample_rate_hz;
  pre_n_ = grid_samples(config.pre_s, fs);
  post_n_ = grid_samples(config.post_s, fs);
  period_ns_ = grid_period_ns(fs);
  sample_rate_hz_ = fs;
  present_ = present;
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    history_[s].assign(std::max<std::size_t>(pre_n_, 1), 0.0);
    history_valid_[s].assign(std::max<std::size_t>(pre_n_, 1), 0);
  }
  captures_.assign(config.max_captures, Capture{});
  for (Capture& c : captures_) {
    for (auto& d : c.data) d.assign(window_samples(), 0.0);
  }
  history_head_ = history_size_ = 0;
  last_valid_.fill(0.0);
}

void CaptureRing::hold(const DetectorRow& row) noexcept {
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    if (row.valid[s]) last_valid_[s] = row.value[s];
  }
}

void CaptureRing::remember(const DetectorRow& row) noexcept {
  if (pre_n_ == 0) return;
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    history_[s][history_head_] = last_valid_[s];
    history_valid_[s][history_head_] = row.valid[s] ? 1 : 0;
  }
  history_head_ = (history_head_ + 1) % pre_n_;
  history_size_ = std::min(history_size_ + 1, pre_n_);
}

Capture* CaptureRing::open(std::int64_t now_ns) noexcept {
  const auto slot = std::find_if(captures_.begin(), captures_.end(), [](const Capture& c) { return !c.active; });
  if (slot == captures_.end()) return nullptr;
  Capture& c = *slot;
  c.active = true;
  c.event = Event{};
  c.invalid.fill(0);
  c.mismatch_run = 0;
  c.tcc_min = -1;
  const std::size_t oldest = (history_head_ + pre_n_ - history_size_) % std::max<std::size_t>(pre_n_, 1);
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    for (std::size_t i = 0; i < history_size_; ++i) {
      const std::size_t h = (oldest + i) % pre_n_;
      c.data[s][i] = history_[s][h];
      if (history_valid_[s][h] == 0) ++c.invalid[s];
    }
  }
  c.size = history_size_;
  c.trigger = history_size_;
  c.release = 0;
  c.t0_ns = now_ns - static_cast<std::int64_t>(history_size_) * period_ns_;
  return &c;
}

void CaptureRing::append(Capture& c, const DetectorRow& row) noexcept {
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    c.data[s][c.size] = last_valid_[s];
    if (!row.valid[s]) ++c.invalid[s];
  }
  if (row.tcc_state >= 0) c.tcc_min = c.tcc_min < 0 ? row.tcc_state : std::min(c.tcc_min, row.tcc_state);
  ++c.size;
}

Capture* CaptureRing::find(std::uint64_t id) noexcept {
  for (Capture& c : captures_) {
    if (c.active && c.event.id == id) return &c;
  }
  return nullptr;
}

void CaptureRing::view(const Capture& c, EventWindow& w) const noexcept {
  w.sample_rate_hz = sample_rate_hz_;
  w.t0_ns = c.t0_ns;
  w.size = c.size;
  w.trigger = c.trigger;
  w.sb_release = c.release;
  w.onset = c.onset;
  for (std::size_t s = 0; s < window_signal_count; ++s) {
    w.signal[s] = std::span<const double>(c.data[s].data(), c.size);
    w.invalid[s] = c.invalid[s];
    w.present[s] = present_[s];
  }
}

}  // namespace dl::detect

// replay_reader.cpp — see replay_reader.hpp for the design note.
#include "daemon/replay_reader.hpp"

#include <chrono>
#include <fstream>
#include <memory>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "can/candump.hpp"

namespace dl::daemon {

namespace {
constexpr std::uint64_t malformed_shown = 20;
}

ReplayReader::ReplayReader(std::vector<std::string> paths, double rate_x, FrameRing& ring, rt::Doorbell& doorbell)
    : paths_(std::move(paths)), rate_x_(rate_x), ring_(ring), doorbell_(doorbell) {
  for (const auto& p : paths_) {
    if (!std::ifstream(p).good()) throw std::runtime_error(p + ": cannot open the replay log");
  }
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

ReplayReader::~ReplayReader() { stop(); }

void ReplayReader::stop() noexcept {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
}

bool ReplayReader::play(const std::string& path, const std::stop_token& stop, std::int64_t& shift_ns) noexcept {
  using clock = std::chrono::steady_clock;
  std::int64_t last_ns = 0;
  bool any = false;
  try {
    can::CandumpReader reader(path);
    reader.on_diagnostic([this, &path](const can::LogDiagnostic& d) {
      const std::uint64_t n = malformed_.load(std::memory_order_relaxed) + 1;
      malformed_.store(n, std::memory_order_relaxed);
      if (n <= malformed_shown) spdlog::warn("replay: {}", d.to_string());
      if (n == malformed_shown) spdlog::warn("replay: {}: further malformed lines only counted", path);
    });
    const std::uint64_t before = frames_read_.load(std::memory_order_relaxed);
    can::CanFrame frame;
    while (!stop.stop_requested() && reader.next(frame)) {
      frames_read_.store(before + reader.frame_count(), std::memory_order_relaxed);
      lines_.store(reader.line_number(), std::memory_order_relaxed);
      if (!any && !first_) shift_ns = last_end_ns_ + 1'000'000'000 - frame.timestamp_ns;
      any = true;
      frame.timestamp_ns += shift_ns;
      last_ns = frame.timestamp_ns;
      if (first_) {
        first_ns_ = frame.timestamp_ns;
        start_ = clock::now();
        first_ = false;
      }
      if (rate_x_ > 0.0) {
        const auto due = start_ + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                      static_cast<double>(frame.timestamp_ns - first_ns_) / rate_x_));
        // Short steps, so a stop request is seen within 50 ms even across a long pause.
        while (!stop.stop_requested() && clock::now() < due)
          std::this_thread::sleep_until(std::min(due, clock::now() + std::chrono::milliseconds(50)));
        ring_.try_push(frame);  // a full ring drops, as a bus would
        doorbell_.ring();
      } else {
        while (!stop.stop_requested() && ring_.write_available() == 0)
          std::this_thread::sleep_for(std::chrono::microseconds(50));
        ring_.try_push(frame);
        doorbell_.ring();
      }
    }
  } catch (const std::exception& e) {
    spdlog::error("replay: {}: {}", path, e.what());
  }
  if (any) last_end_ns_ = last_ns;
  return !stop.stop_requested();
}

void ReplayReader::run(const std::stop_token& stop) noexcept {
  std::int64_t shift_ns = 0;
  for (const auto& p : paths_) {
    if (!play(p, stop, shift_ns)) break;
  }
  done_.store(true, std::memory_order_release);
  doorbell_.ring();  // a consumer parked on an empty ring sees done() now, not at its timeout
}

ReplayStats ReplayReader::stats() const noexcept {
  ReplayStats s;
  s.frames_read = frames_read_.load(std::memory_order_relaxed);
  s.malformed_lines = malformed_.load(std::memory_order_relaxed);
  s.lines = lines_.load(std::memory_order_relaxed);
  s.ring_drops = ring_.dropped();
  s.done = done();
  return s;
}

}  // namespace dl::daemon

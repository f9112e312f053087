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

ReplayReader::ReplayReader(const std::string& path, double rate_x, FrameRing& ring)
    : path_(path), rate_x_(rate_x), ring_(ring) {
  if (path != "-" && !std::ifstream(path).good()) throw std::runtime_error(path + ": cannot open the replay log");
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

ReplayReader::~ReplayReader() { stop(); }

void ReplayReader::stop() noexcept {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
}

void ReplayReader::run(const std::stop_token& stop) noexcept {
  try {
    can::CandumpReader reader(path_);
    reader.on_diagnostic([this](const can::LogDiagnostic& d) {
      const std::uint64_t n = malformed_.load(std::memory_order_relaxed) + 1;
      malformed_.store(n, std::memory_order_relaxed);
      if (n <= malformed_shown) spdlog::warn("replay: {}", d.to_string());
      if (n == malformed_shown) spdlog::warn("replay: {}: further malformed lines only counted", path_);
    });
    using clock = std::chrono::steady_clock;
    const auto start = clock::now();
    std::int64_t first_ns = 0;
    bool first = true;
    can::CanFrame frame;
    while (!stop.stop_requested() && reader.next(frame)) {
      frames_read_.store(reader.frame_count(), std::memory_order_relaxed);
      lines_.store(reader.line_number(), std::memory_order_relaxed);
      if (first) {
        first_ns = frame.timestamp_ns;
        first = false;
      }
      if (rate_x_ > 0.0) {
        const auto due = start + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                     static_cast<double>(frame.timestamp_ns - first_ns) / rate_x_));
        // Sleep in short steps so a stop request is seen within 50 ms even across a long gap.
        while (!stop.stop_requested() && clock::now() < due)
          std::this_thread::sleep_until(std::min(due, clock::now() + std::chrono::milliseconds(50)));
        ring_.try_push(frame);  // a full ring drops, as a bus would
      } else {
        while (!stop.stop_requested() && ring_.write_available() == 0) std::this_thread::sleep_for(std::chrono::microseconds(50));
        ring_.try_push(frame);
      }
    }
    lines_.store(reader.line_number(), std::memory_order_relaxed);
    frames_read_.store(reader.frame_count(), std::memory_order_relaxed);
  } catch (const std::exception& e) {
    spdlog::error("replay: {}: {}", path_, e.what());
  }
  done_.store(true, std::memory_order_release);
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

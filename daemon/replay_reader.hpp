// replay_reader.hpp — the reader thread for a candump log: the same producer role as
// SocketCanReader, so the processing side cannot tell a replay from a bus.
//
// Design note. Two paces. At a real-time rate (rate_x > 0: 1 = recorded pace, 2 = twice as
// fast) frames are released when their recorded time comes and a full ring drops them, counted,
// exactly as a bus would: the replay measures whether the daemon keeps up. As fast as possible
// (rate_x == 0) the reader waits for room instead, so a replay is lossless and gives byte for byte
// the events and ROM of `driveline analyze` over the same log. Frames keep their recorded
// timestamps (the pipeline's time base is the data's). Malformed lines are counted and the first
// few reported through the log; the log's end or a read error ends the thread (done()).
// Several logs play back to back: each later one is shifted in time to start a second after the
// one before it ended, so the pipeline's clock never runs backwards (it sees a 1 s pause).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "daemon/frame_ring.hpp"
#include "rt/doorbell.hpp"

namespace dl::daemon {

struct ReplayStats {
  std::uint64_t frames_read = 0;
  std::uint64_t malformed_lines = 0;
  std::uint64_t ring_drops = 0;
  std::uint64_t lines = 0;
  bool done = false;
};

class ReplayReader {
 public:
  // Opens the log (throws std::runtime_error naming it when it cannot) and starts the thread.
  // The doorbell is rung after each push and once at the end (done()).
  ReplayReader(std::vector<std::string> paths, double rate_x, FrameRing& ring, rt::Doorbell& doorbell);
  ~ReplayReader();  // stops and joins
  ReplayReader(const ReplayReader&) = delete;
  ReplayReader& operator=(const ReplayReader&) = delete;
  ReplayReader(ReplayReader&&) = delete;
  ReplayReader& operator=(ReplayReader&&) = delete;

  void stop() noexcept;
  [[nodiscard]] ReplayStats stats() const noexcept;
  [[nodiscard]] bool done() const noexcept { return done_.load(std::memory_order_acquire); }

 private:
  void run(const std::stop_token& stop) noexcept;
  // Plays one log; returns false when stopped. shift_ns moves its frames in time.
  bool play(const std::string& path, const std::stop_token& stop, std::int64_t& shift_ns) noexcept;

  std::vector<std::string> paths_;
  std::chrono::steady_clock::time_point start_{};
  std::int64_t first_ns_ = 0;
  bool first_ = true;
  std::int64_t last_end_ns_ = 0;
  double rate_x_;
  FrameRing& ring_;
  rt::Doorbell& doorbell_;
  std::atomic<std::uint64_t> frames_read_{0}, malformed_{0}, lines_{0};
  std::atomic<bool> done_{false};
  std::jthread thread_;
};

}  // namespace dl::daemon

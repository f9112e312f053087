// frame_output.hpp — the output thread: frames the daemon publishes, from a ring to a SocketCAN
// interface and/or a candump log.
//
// Design note. Writing a file or sending on a socket may block (a full kernel queue, a slow
// disk), so the processing thread never does it: it pushes the encoded frames into an SPSC ring
// (discard-new when full, counted) and this thread drains the ring. A bus that is down is
// CanLink's to recover (re-opened with back-off, frames sent meanwhile counted as lost); the log
// is written through can::CandumpWriter, exactly as candump -l prints. stop() drains what is
// queued before closing, so a clean shutdown loses nothing.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "can/candump.hpp"
#include "can/socketcan.hpp"
#include "daemon/frame_ring.hpp"

namespace dl::daemon {

struct OutputStats {
  std::uint64_t queued = 0;
  std::uint64_t ring_drops = 0;  // found the ring full
  std::uint64_t written = 0;     // into the log
  std::uint64_t sent = 0;        // onto the bus
  std::uint64_t send_failures = 0;
  bool log_error = false;
};

class FrameOutput {
 public:
  // Either may be empty. Throws std::runtime_error when the log cannot be opened or
  // can::SocketCanError when the interface cannot be set up.
  FrameOutput(const std::string& log_path, const std::string& interface, std::size_t ring_frames = 4096);
  ~FrameOutput();
  FrameOutput(const FrameOutput&) = delete;
  FrameOutput& operator=(const FrameOutput&) = delete;
  FrameOutput(FrameOutput&&) = delete;
  FrameOutput& operator=(FrameOutput&&) = delete;

  // Processing thread: never blocks; false (counted) when the ring is full.
  bool push(const can::CanFrame& frame) noexcept { return ring_.try_push(frame); }
  // Drains, closes the log; idempotent. Returns false when the log could not be written.
  bool stop() noexcept;
  [[nodiscard]] OutputStats stats() const noexcept;
  [[nodiscard]] bool enabled() const noexcept { return log_ != nullptr || link_ != nullptr; }

 private:
  void run(const std::stop_token& stop) noexcept;
  void write(const can::CanFrame& frame) noexcept;

  FrameRing ring_;
  std::string log_path_;
  std::string iface_name_;
  std::unique_ptr<can::CandumpWriter> log_;
  std::unique_ptr<can::CanLink> link_;
  std::atomic<std::uint64_t> written_{0}, sent_{0}, send_failures_{0};
  std::atomic<bool> log_error_{false};
  bool stopped_ = false;
  std::jthread thread_;
};

}  // namespace dl::daemon

// socketcan_reader.hpp — the reader thread: can::CanLink -> FrameRing.
//
// Design note. The receive loop runs on its own thread so the kernel queue is drained however
// long the pipeline takes over one batch; the only thing between the two is the SPSC ring. The
// loop does no allocation and takes no lock: recvmmsg into the link's preallocated buffers, one
// bulk push per batch (a full ring drops the rest of the batch and counts it), then a handful
// of relaxed stores publishing the counters. Link losses and re-opens are handled by CanLink;
// the reader only counts them, so the consumer sees them in stats() without any callback
// crossing threads. Stopping wakes the loop within poll_timeout_ms.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "can/socketcan.hpp"
#include "daemon/frame_ring.hpp"
#include "rt/doorbell.hpp"

namespace dl::daemon {

struct ReaderStats {
  std::uint64_t frames_received = 0;  // from the kernel (data and error frames)
  std::uint64_t error_frames = 0;
  std::uint64_t kernel_drops = 0;  // SO_RXQ_OVFL
  std::uint64_t ring_drops = 0;    // found the ring full
  std::uint64_t bad_size_reads = 0;
  std::uint64_t link_downs = 0;
  std::uint64_t reconnects = 0;
  std::uint64_t reopen_failures = 0;
  bool link_up = false;
};

class SocketCanReader {
 public:
  // Opens the link (throws SocketCanError on a setup failure) and starts the thread. The ring
  // must outlive the reader; the reader is its only producer. The doorbell is rung after each
  // received batch.
  SocketCanReader(can::SocketCanOptions options, FrameRing& ring, rt::Doorbell& doorbell, can::LinkBackoff backoff = {},
                  int poll_timeout_ms = 50);
  ~SocketCanReader();  // stops and joins
  SocketCanReader(const SocketCanReader&) = delete;
  SocketCanReader& operator=(const SocketCanReader&) = delete;
  SocketCanReader(SocketCanReader&&) = delete;
  SocketCanReader& operator=(SocketCanReader&&) = delete;

  void stop() noexcept;                              // idempotent; returns once the thread has ended
  [[nodiscard]] ReaderStats stats() const noexcept;  // any thread

 private:
  void run(const std::stop_token& stop) noexcept;
  void publish() noexcept;

  struct Published {
    std::atomic<std::uint64_t> frames_received{0}, error_frames{0}, kernel_drops{0}, bad_size_reads{0};
    std::atomic<std::uint64_t> link_downs{0}, reconnects{0}, reopen_failures{0};
    std::atomic<bool> link_up{false};
  };

  can::CanLink link_;
  FrameRing& ring_;
  rt::Doorbell& doorbell_;
  int poll_timeout_ms_;
  std::vector<can::CanFrame> batch_;
  Published published_;
  std::jthread thread_;  // last: starts after everything it uses exists
};

}  // namespace dl::daemon

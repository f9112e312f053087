// socketcan_reader.cpp — see socketcan_reader.hpp for the design note.
#include "daemon/socketcan_reader.hpp"

#include <span>

namespace dl::daemon {

using namespace can;

SocketCanReader::SocketCanReader(SocketCanOptions options, FrameRing& ring, rt::Doorbell& doorbell, LinkBackoff backoff,
                                 int poll_timeout_ms)
    : link_(std::move(options), backoff),
      ring_(ring),
      doorbell_(doorbell),
      poll_timeout_ms_(poll_timeout_ms),
      batch_(link_.options().batch) {
  published_.link_up.store(link_.up(), std::memory_order_relaxed);
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

SocketCanReader::~SocketCanReader() { stop(); }

void SocketCanReader::stop() noexcept {
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
}

void SocketCanReader::run(const std::stop_token& stop) noexcept {
  while (!stop.stop_requested()) {
    const LinkResult r = link_.poll(batch_, poll_timeout_ms_);
    if (r.frames > 0) {
      ring_.push_bulk(std::span<const CanFrame>(batch_.data(), r.frames));
      doorbell_.ring();
    }
    publish();
  }
}

void SocketCanReader::publish() noexcept {
  const SocketCanCounters c = link_.counters();
  const LinkCounters& l = link_.link_counters();
  constexpr auto relaxed = std::memory_order_relaxed;
  published_.frames_received.store(c.frames_received, relaxed);
  published_.error_frames.store(c.error_frames, relaxed);
  published_.kernel_drops.store(c.kernel_drops, relaxed);
  published_.bad_size_reads.store(c.bad_size_reads, relaxed);
  published_.link_downs.store(l.downs, relaxed);
  published_.reconnects.store(l.reconnects, relaxed);
  published_.reopen_failures.store(l.reopen_failures, relaxed);
  published_.link_up.store(link_.up(), relaxed);
}

ReaderStats SocketCanReader::stats() const noexcept {
  constexpr auto relaxed = std::memory_order_relaxed;
  ReaderStats s;
  s.frames_received = published_.frames_received.load(relaxed);
  s.error_frames = published_.error_frames.load(relaxed);
  s.kernel_drops = published_.kernel_drops.load(relaxed);
  s.bad_size_reads = published_.bad_size_reads.load(relaxed);
  s.link_downs = published_.link_downs.load(relaxed);
  s.reconnects = published_.reconnects.load(relaxed);
  s.reopen_failures = published_.reopen_failures.load(relaxed);
  s.link_up = published_.link_up.load(relaxed);
  s.ring_drops = ring_.dropped();
  return s;
}

}  // namespace dl::daemon

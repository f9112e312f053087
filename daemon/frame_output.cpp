// frame_output.cpp — see frame_output.hpp for the design note.
#include "daemon/frame_output.hpp"

#include <array>
#include <chrono>
#include <span>

#include <spdlog/spdlog.h>

namespace dl::daemon {

FrameOutput::FrameOutput(const std::string& log_path, const std::string& interface, std::size_t ring_frames)
    : ring_(ring_frames), log_path_(log_path), iface_name_(interface.empty() ? "rom0" : interface) {
  if (!log_path.empty()) log_ = std::make_unique<can::CandumpWriter>(log_path);
  if (!interface.empty()) {
    can::SocketCanOptions o;
    o.interface = interface;
    o.receive = false;  // send-only: the input has its own socket
    o.error_mask = 0;
    link_ = std::make_unique<can::CanLink>(std::move(o));
  }
  thread_ = std::jthread([this](const std::stop_token& stop) { run(stop); });
}

FrameOutput::~FrameOutput() { stop(); }

void FrameOutput::write(const can::CanFrame& frame) noexcept {
  if (log_ != nullptr && !log_error_.load(std::memory_order_relaxed)) {
    try {
      log_->write(frame, iface_name_);
      written_.store(written_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    } catch (const std::exception& e) {
      log_error_.store(true, std::memory_order_relaxed);
      spdlog::error("output log {}: {}", log_path_, e.what());
    }
  }
  if (link_ != nullptr) {
    const can::LinkResult r = link_->send(frame);
    if (r.status == can::IoStatus::ok) {
      sent_.store(sent_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    } else {
      send_failures_.store(send_failures_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
  }
}

void FrameOutput::run(const std::stop_token& stop) noexcept {
  std::array<can::CanFrame, 64> batch{};
  while (true) {
    const std::size_t n = ring_.pop_bulk(batch);
    for (std::size_t i = 0; i < n; ++i) write(batch[i]);
    if (n == 0) {
      if (stop.stop_requested()) break;  // drained
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
}

bool FrameOutput::stop() noexcept {
  if (stopped_) return !log_error_.load();
  stopped_ = true;
  if (thread_.joinable()) {
    thread_.request_stop();
    thread_.join();
  }
  if (log_ != nullptr && !log_error_.load()) {
    try {
      log_->close();
    } catch (const std::exception& e) {
      log_error_.store(true);
      spdlog::error("output log {}: {}", log_path_, e.what());
    }
  }
  return !log_error_.load();
}

OutputStats FrameOutput::stats() const noexcept {
  OutputStats s;
  s.queued = ring_.pushed();
  s.ring_drops = ring_.dropped();
  s.written = written_.load(std::memory_order_relaxed);
  s.sent = sent_.load(std::memory_order_relaxed);
  s.send_failures = send_failures_.load(std::memory_order_relaxed);
  s.log_error = log_error_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace dl::daemon

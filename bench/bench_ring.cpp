// Ring throughput: CanFrames through dl::daemon::FrameRing between two threads (target >= 20 M/s).
//
// The benchmark thread is the producer; a second thread consumes in bulk and checks every
// frame's sequence number, so a broken ring cannot look fast. The producer retries on a full
// ring instead of dropping, so the figure is the sustainable rate with nothing lost
// (frames/s counter, wall-clock time). Both sides spin briefly, then yield. Run:
//   cmake --preset release && cmake --build build/release --target driveline_bench
//   build/release/bin/driveline_bench --benchmark_filter=ring
#include <benchmark/benchmark.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <thread>

#include "daemon/frame_ring.hpp"

namespace {

using dl::can::CanFrame;

// Spin a little, then give the core away: on a loaded 2-core machine the other side may be
// waiting for this very core, and pure spinning would measure the scheduler, not the ring.
inline void backoff(bool idle_now, int& idle) {
  if (!idle_now) {
    idle = 0;
  } else if (++idle > 64) {
    std::this_thread::yield();
  }
}

struct Consumer {
  explicit Consumer(dl::daemon::FrameRing& ring) : ring_(ring), thread_([this] { run(); }) {}
  ~Consumer() {
    stop_.store(true, std::memory_order_release);
    thread_.join();
  }
  Consumer(const Consumer&) = delete;
  Consumer& operator=(const Consumer&) = delete;

  void wait_for(std::uint64_t frames) const {
    while (consumed_.load(std::memory_order_acquire) < frames) std::this_thread::yield();
  }
  [[nodiscard]] std::uint64_t out_of_order() const { return out_of_order_.load(std::memory_order_acquire); }

 private:
  void run() {
    std::array<CanFrame, 256> batch{};
    std::uint64_t expected = 0;
    std::uint64_t bad = 0;
    int idle = 0;
    while (!stop_.load(std::memory_order_acquire)) {
      const std::size_t n = ring_.pop_bulk(batch);
      backoff(n == 0, idle);
      for (std::size_t i = 0; i < n; ++i) {
        bad += static_cast<std::uint64_t>(batch[i].timestamp_ns) != expected ? 1U : 0U;
        ++expected;
      }
      if (n != 0) {
        consumed_.store(expected, std::memory_order_release);
        out_of_order_.store(bad, std::memory_order_release);
      }
    }
  }

  dl::daemon::FrameRing& ring_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> consumed_{0};
  std::atomic<std::uint64_t> out_of_order_{0};
  std::thread thread_;
};

constexpr std::size_t frames_per_iteration = 4096;

void report(benchmark::State& state, std::uint64_t frames, const Consumer& consumer) {
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["out_of_order"] = static_cast<double>(consumer.out_of_order());
  if (consumer.out_of_order() != 0) state.SkipWithError("frames arrived out of order");
}

// Producer pushes one frame at a time (as a reader doing recvmsg would).
void BM_ring_push_single(benchmark::State& state) {
  dl::daemon::FrameRing ring(static_cast<std::size_t>(state.range(0)));
  Consumer consumer(ring);
  CanFrame frame{};
  frame.id = 0x123;
  frame.len = 8;
  std::uint64_t seq = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < frames_per_iteration; ++i) {
      frame.timestamp_ns = static_cast<std::int64_t>(seq);
      for (int idle = 0; !ring.try_push(frame);) backoff(true, idle);
      ++seq;
    }
  }
  consumer.wait_for(seq);
  report(state, seq, consumer);
}

// Producer pushes batches of 32 (as SocketCanReader does with one recvmmsg batch).
void BM_ring_push_bulk32(benchmark::State& state) {
  dl::daemon::FrameRing ring(static_cast<std::size_t>(state.range(0)));
  Consumer consumer(ring);
  std::array<CanFrame, 32> batch{};
  for (CanFrame& f : batch) f.len = 8;
  std::uint64_t seq = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < frames_per_iteration; i += batch.size()) {
      for (CanFrame& f : batch) f.timestamp_ns = static_cast<std::int64_t>(seq++);
      std::span<const CanFrame> rest(batch);
      for (int idle = 0; !rest.empty();) {
        // A full ring drops the tail (and counts it); here the tail is offered again.
        const std::size_t pushed = ring.push_bulk(rest);
        rest = rest.subspan(pushed);
        backoff(pushed == 0, idle);
      }
    }
  }
  consumer.wait_for(seq);
  report(state, seq, consumer);
}

// Reference, not the target: one thread pushes 256 then pops 256 — the ring's own cost per
// frame with no second core involved (no cache-line transfer, no scheduling).
void BM_ring_one_thread(benchmark::State& state) {
  dl::daemon::FrameRing ring(1024);
  std::array<CanFrame, 256> out{};
  CanFrame frame{};
  frame.len = 8;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < out.size(); ++i) {
      frame.timestamp_ns = static_cast<std::int64_t>(frames + i);
      ring.try_push(frame);
    }
    frames += ring.pop_bulk(out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_ring_one_thread);
BENCHMARK(BM_ring_push_single)->Arg(1024)->Arg(65536)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_ring_push_bulk32)->Arg(1024)->Arg(65536)->UseRealTime()->MinTime(1.0);

// spsc_ring.hpp — the fixed-capacity lock-free queue between the CAN reader and the pipeline.
//
// Design note. The reader thread must never block on a slow consumer: a frame that finds the
// ring full is dropped and counted, and the count is visible to anyone (the daemon logs it, the
// health report carries it). The queue itself is boost::lockfree::spsc_queue (Debian
// libboost-dev), not hand-written: a wait-free ring with acquire/release indices on separate
// cache lines. This wrapper adds the policy around it — fixed capacity chosen once at
// construction (the only allocation), discard-new on overflow with a drop counter, bulk push
// (a recvmmsg batch in one go) and bulk pop (the consumer drains what is there in one call).
//
// Contract (single producer, single consumer):
//   * exactly one thread calls the producer functions (try_push, push_bulk, write_available),
//   * exactly one thread calls the consumer functions (try_pop, pop_bulk, read_available),
//   * the counters (dropped, pushed, popped, capacity) may be read from any thread at any time;
//     they are monotonic and relaxed, so a reader sees a recent, not an instantaneous, value.
// Breaking the first two rules is a data race; nothing checks it at run time.
// The ring owns its storage and is neither copyable nor movable, so nobody can end up holding
// a reference into a moved-from ring while the other thread still uses it.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <boost/lockfree/spsc_queue.hpp>

namespace dl::rt {

// Larger than any sane ring: a capacity beyond this is a configuration mistake, not a wish.
inline constexpr std::size_t max_ring_capacity = std::size_t{1} << 28;

template <typename T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "the ring copies items by value");

 public:
  // capacity: the number of items the ring holds at once, 1..max_ring_capacity.
  // Throws std::invalid_argument otherwise (start-up time, never on the real-time path).
  explicit SpscRing(std::size_t capacity) : capacity_(checked(capacity)), queue_(capacity_) {}
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  SpscRing(SpscRing&&) = delete;
  SpscRing& operator=(SpscRing&&) = delete;
  ~SpscRing() = default;

  // Producer. False when the ring was full: the item is dropped and counted.
  bool try_push(const T& item) noexcept {
    if (queue_.push(item)) {
      bump(producer_.pushed, 1);
      return true;
    }
    bump(producer_.dropped, 1);
    return false;
  }

  // Producer. Pushes as many leading items as fit; the rest are dropped and counted.
  // Returns the number pushed.
  std::size_t push_bulk(std::span<const T> items) noexcept {
    const std::size_t pushed = queue_.push(items.data(), items.size());
    bump(producer_.pushed, pushed);
    if (pushed != items.size()) bump(producer_.dropped, items.size() - pushed);
    return pushed;
  }

  // Consumer. Moves up to out.size() items, oldest first, into out; returns how many.
  std::size_t pop_bulk(std::span<T> out) noexcept {
    const std::size_t popped = queue_.pop(out.data(), out.size());
    bump(consumer_.popped, popped);
    return popped;
  }

  // Consumer. False when the ring is empty.
  bool try_pop(T& out) noexcept { return pop_bulk(std::span<T>(&out, 1)) == 1; }

  [[nodiscard]] std::size_t read_available() const noexcept { return queue_.read_available(); }    // consumer
  [[nodiscard]] std::size_t write_available() const noexcept { return queue_.write_available(); }  // producer

  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return producer_.dropped.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t pushed() const noexcept { return producer_.pushed.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t popped() const noexcept { return consumer_.popped.load(std::memory_order_relaxed); }

 private:
  static std::size_t checked(std::size_t capacity) {
    if (capacity == 0 || capacity > max_ring_capacity) {
      throw std::invalid_argument("SpscRing: capacity must be 1.." + std::to_string(max_ring_capacity) + ", got " +
                                  std::to_string(capacity));
    }
    return capacity;
  }
  // Each counter has one writer, so a relaxed load + store is enough (no read-modify-write).
  static void bump(std::atomic<std::uint64_t>& counter, std::size_t n) noexcept {
    counter.store(counter.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
  }

  // Producer-written and consumer-written counters on their own cache lines, away from the
  // queue's indices, so counting adds no cache-line traffic between the two threads.
  struct alignas(64) ProducerCounters {
    std::atomic<std::uint64_t> pushed{0};
    std::atomic<std::uint64_t> dropped{0};
  };
  struct alignas(64) ConsumerCounters {
    std::atomic<std::uint64_t> popped{0};
  };

  std::size_t capacity_;
  boost::lockfree::spsc_queue<T> queue_;
  ProducerCounters producer_;
  ConsumerCounters consumer_;
};

}  // namespace dl::rt

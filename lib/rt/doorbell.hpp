// doorbell.hpp — how a producer wakes a consumer that found its SPSC ring empty.
//
// Design note. A consumer that polls an empty ring must either spin (a whole core), sleep a fixed
// time (every frame that arrives meanwhile waits up to that long: a 250 us sleep put the daemon's
// p99.9 at 1.3 ms on this project's bench) or be woken. The doorbell wakes it, and costs the
// producer a system call only when the consumer is actually parked: the consumer raises `parked`,
// re-checks the ring and only then waits; the producer, after each push, takes the flag down and
// posts only if it found it up. With a seq_cst fence on each side (a Dekker pair) either the
// producer sees the flag or the consumer sees the item, so no push is slept through. A busy
// consumer costs the producer one atomic exchange per push.
//
// The wait is bounded (the caller's timeout), so the consumer still runs its periodic work
// (watchdog, health line, stop flag) when nothing arrives. A post that races a timeout leaves the
// semaphore at 1 and the next wait returns at once: one spurious wake-up, never a lost one.
// A POSIX semaphore (a futex in glibc) rather than an eventfd or a condition variable: both
// threads are in one process, it needs no mutex, and sem_post is async-signal-safe.
//
// Contract: one producer thread calls ring(), one consumer thread calls wait_for(); no heap.
#pragma once

#include <semaphore.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <ctime>

namespace dl::rt {

class Doorbell {
 public:
  Doorbell() noexcept { sem_init(&sem_, 0, 0); }
  ~Doorbell() { sem_destroy(&sem_); }
  Doorbell(const Doorbell&) = delete;
  Doorbell& operator=(const Doorbell&) = delete;
  Doorbell(Doorbell&&) = delete;
  Doorbell& operator=(Doorbell&&) = delete;

  // Producer, after a push (or when it ends): wakes the consumer if it is parked.
  void ring() noexcept {
    std::atomic_thread_fence(std::memory_order_seq_cst);
    if (parked_.exchange(false, std::memory_order_relaxed)) {
      sem_post(&sem_);
      rings_.fetch_add(1, std::memory_order_relaxed);
    }
  }

  // Consumer: parks for at most timeout_ns, unless still_empty() is already false. Returns false
  // on a timeout (nothing rang), true otherwise (rung, interrupted, or never parked).
  template <class StillEmpty>
  bool wait_for(std::int64_t timeout_ns, StillEmpty&& still_empty) noexcept {
    parked_.store(true, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_seq_cst);
    bool woken = true;
    if (still_empty()) {
      const timespec due = deadline(timeout_ns);
      // 0: rung; EINTR: a signal, which the caller wants to look at (a stop flag) as much as a ring.
      woken = sem_clockwait(&sem_, CLOCK_MONOTONIC, &due) == 0 || errno != ETIMEDOUT;
    }
    parked_.store(false, std::memory_order_relaxed);
    return woken;
  }

  // How many times the producer found the consumer parked and posted (any thread; relaxed).
  [[nodiscard]] std::uint64_t rings() const noexcept { return rings_.load(std::memory_order_relaxed); }

 private:
  static timespec deadline(std::int64_t timeout_ns) noexcept {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    const std::int64_t ns = static_cast<std::int64_t>(t.tv_nsec) + (timeout_ns > 0 ? timeout_ns : 0);
    t.tv_sec += static_cast<time_t>(ns / 1'000'000'000);
    t.tv_nsec = static_cast<long>(ns % 1'000'000'000);
    return t;
  }

  std::atomic<bool> parked_{false};
  std::atomic<std::uint64_t> rings_{0};
  sem_t sem_{};
};

}  // namespace dl::rt

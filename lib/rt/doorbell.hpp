// doorbell.hpp — how a producer wakes a consumer that found its SPSC ring empty.
//
// Design note. A consumer that polls an empty ring must either spin (a whole core), sleep a fixed
// time (every frame that arrives meanwhile waits up to that long: a 250 us sleep put the daemon's
// p99.9 at 0.9-1.3 ms on this project's bench) or be woken. The doorbell wakes it, and costs the
// producer a system call only when the consumer is actually parked: the consumer raises `parked`,
// re-checks the ring and only then waits; the producer, after each push, takes the flag down and
// posts only if it found it up. With a seq_cst fence on each side (a Dekker pair) either the
// producer sees the flag or the consumer sees the item, so no push is slept through. A busy
// consumer costs the producer one atomic exchange per push.
//
// The wait is bounded (the caller's timeout), so the consumer still runs its periodic work
// (watchdog, health line, stop flag) when nothing arrives. A post can land when the consumer no
// longer sleeps (it timed out, or found an item and did not park): the token stays, and the next
// wait that sleeps returns at once and uses it up: a spurious wake-up (one more turn of the
// caller's loop), never a lost one. Tokens can outnumber such waits only while the producer keeps
// racing a consumer that does not park, and each later sleeping wait takes one.
// A POSIX semaphore (a futex in glibc) rather than an eventfd or a condition variable: both
// threads are in one process, it needs no mutex, and sem_post is async-signal-safe.
//
// Contract: one producer thread calls ring(), one consumer thread calls wait_for(); no heap.
#pragma once

#include <semaphore.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <ctime>

namespace dl::rt {

class Doorbell {
 public:
  Doorbell() noexcept {
    if (sem_init(&sem_, 0, 0) != 0) std::abort();  // cannot fail on Linux for a process-private 0
  }
  ~Doorbell() { sem_destroy(&sem_); }
  Doorbell(const Doorbell&) = delete;
  Doorbell& operator=(const Doorbell&) = delete;
  Doorbell(Doorbell&&) = delete;
  Doorbell& operator=(Doorbell&&) = delete;

  // Producer, after a push (or when it ends): wakes the consumer if it is parked.
  void ring() noexcept {
    full_fence();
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
    full_fence();
    bool woken = true;
    if (still_empty()) {
      parks_.fetch_add(1, std::memory_order_relaxed);
      const timespec due = deadline(timeout_ns);
      // 0: rung; EINTR: a signal, which the caller wants to look at (a stop flag) as much as a ring.
      if (sem_clockwait(&sem_, CLOCK_MONOTONIC, &due) != 0) {
        const int e = errno;
        woken = e == EINTR;
        // Anything else (EINVAL: a broken semaphore) must not turn the caller's loop into a spin:
        // sleep out the timeout instead, as a plain sleeping consumer would.
        if (e != EINTR && e != ETIMEDOUT) clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, nullptr);
      }
    }
    parked_.store(false, std::memory_order_relaxed);
    return woken;
  }

  // How many times the producer found the consumer parked and posted, and how many times the
  // consumer parked (any thread; relaxed).
  [[nodiscard]] std::uint64_t rings() const noexcept { return rings_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t parks() const noexcept { return parks_.load(std::memory_order_relaxed); }

 private:
  // The Dekker pair needs the fences; ThreadSanitizer does not model them (GCC says so, -Wtsan). No
  // plain data is published through them, only through the ring's own atomics, which it does see.
  static void full_fence() noexcept {
#if defined(__SANITIZE_THREAD__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wtsan"
#endif
    std::atomic_thread_fence(std::memory_order_seq_cst);
#if defined(__SANITIZE_THREAD__)
#pragma GCC diagnostic pop
#endif
  }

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
  std::atomic<std::uint64_t> parks_{0};
  sem_t sem_{};
};

}  // namespace dl::rt

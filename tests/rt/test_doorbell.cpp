// Tests of dl::rt::Doorbell: a wait nobody rings times out, a ring nobody waits for posts nothing,
// and a two-thread run over an SpscRing in which no push is ever slept through.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

#include "rt/doorbell.hpp"
#include "rt/spsc_ring.hpp"

using dl::rt::Doorbell;
using steady = std::chrono::steady_clock;

TEST_CASE("a doorbell nobody rings: the wait times out, no earlier than asked", "[rt][doorbell]") {
  Doorbell bell;
  const auto t0 = steady::now();
  CHECK_FALSE(bell.wait_for(20'000'000, [] { return true; }));
  CHECK(steady::now() - t0 >= std::chrono::milliseconds(20));
  CHECK(bell.rings() == 0);
}

TEST_CASE("a doorbell rung while nobody waits posts nothing, so the next wait still parks", "[rt][doorbell]") {
  Doorbell bell;
  for (int i = 0; i < 10; ++i) bell.ring();
  CHECK(bell.rings() == 0);
  CHECK_FALSE(bell.wait_for(5'000'000, [] { return true; }));  // no stale token: it timed out
}

TEST_CASE("a doorbell does not park when the ring is not empty after the flag is up", "[rt][doorbell]") {
  Doorbell bell;
  const auto t0 = steady::now();
  CHECK(bell.wait_for(10'000'000'000, [] { return false; }));  // 10 s, never slept
  CHECK(steady::now() - t0 < std::chrono::seconds(5));
  bell.ring();  // the consumer is no longer parked: nothing to post
  CHECK(bell.rings() == 0);
}

TEST_CASE("a doorbell wakes a parked consumer: every item arrives, in order, none slept through", "[rt][doorbell]") {
  // The producer pushes in bursts with pauses, so the consumer parks often and the flag races
  // the push both ways. A lost ring would leave an item in the ring for the whole 2 s timeout:
  // counted below as a wait that timed out with an item waiting.
  constexpr std::uint32_t n = 200'000;
  dl::rt::SpscRing<std::uint32_t> ring(64);
  Doorbell bell;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < n; ++i) {
      while (!ring.try_push(i)) std::this_thread::yield();
      bell.ring();
      if (i % 97 == 0) std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
    done.store(true, std::memory_order_release);
    bell.ring();
  });
  std::uint32_t expected = 0;
  std::uint64_t parks = 0, slept_through = 0;
  bool in_order = true;
  while (true) {
    std::uint32_t v = 0;
    if (ring.try_pop(v)) {
      in_order = in_order && v == expected;
      ++expected;
      continue;
    }
    if (done.load(std::memory_order_acquire) && ring.read_available() == 0) break;
    ++parks;
    const bool woken = bell.wait_for(2'000'000'000, [&] { return ring.read_available() == 0; });
    if (!woken && ring.read_available() > 0) ++slept_through;
  }
  producer.join();
  CHECK(in_order);
  CHECK(expected == n);
  CHECK(slept_through == 0);
  CHECK(parks > 0);
  CHECK(bell.rings() > 0);
  CHECK(bell.rings() <= parks);  // a post only for a consumer that parked
}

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

TEST_CASE("a doorbell wakes a parked consumer: ping-pong, every ring heard, none slept through", "[rt][doorbell]") {
  // One item at a time: the producer pushes the next only when the consumer has taken the last,
  // so nothing but the ring can wake a parked consumer. A lost ring leaves the item waiting out
  // the whole 5 s timeout, counted below. The producer's varying pause before each push makes the
  // push land before, during and after the consumer raises its flag and parks.
  constexpr std::uint32_t n = 20'000;
  dl::rt::SpscRing<std::uint32_t> ring(4);
  Doorbell bell;
  std::atomic<std::uint32_t> taken{0};
  std::thread producer([&] {
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::uint32_t pause_us = (i * 7919U) % 5U;  // 0-4 us
      if (pause_us > 0) std::this_thread::sleep_for(std::chrono::microseconds(pause_us * 5));
      while (!ring.try_push(i)) std::this_thread::yield();  // never: one item in flight
      bell.ring();
      while (taken.load(std::memory_order_acquire) <= i) std::this_thread::yield();
    }
  });
  std::uint32_t expected = 0;
  std::uint64_t slept_through = 0;
  bool in_order = true;
  while (expected < n) {
    std::uint32_t v = 0;
    if (ring.try_pop(v)) {
      in_order = in_order && v == expected;
      taken.store(++expected, std::memory_order_release);
      continue;
    }
    const bool woken = bell.wait_for(5'000'000'000, [&] { return ring.read_available() == 0; });
    if (!woken && ring.read_available() > 0) ++slept_through;
  }
  producer.join();
  CHECK(in_order);
  CHECK(slept_through == 0);
  CHECK(bell.parks() > 0);  // the consumer did park, so the rings were what woke it
  CHECK(bell.rings() > 0);
}

TEST_CASE("a doorbell under bursts: every item arrives once, in order", "[rt][doorbell]") {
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
  bool in_order = true;
  while (true) {
    std::uint32_t v = 0;
    if (ring.try_pop(v)) {
      in_order = in_order && v == expected;
      ++expected;
      continue;
    }
    if (done.load(std::memory_order_acquire) && ring.read_available() == 0) break;
    bell.wait_for(2'000'000'000, [&] { return ring.read_available() == 0 && !done.load(std::memory_order_acquire); });
  }
  producer.join();
  CHECK(in_order);
  CHECK(expected == n);
}

// Tests of dl::rt::SpscRing: capacity edges, drop counting, and a two-thread run that checks
// every item arrives once, in order (run it under the asan preset and a TSan build).
#include <catch2/catch.hpp>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <thread>
#include <vector>

#include "can/can_frame.hpp"
#include "rt/spsc_ring.hpp"

using dl::rt::SpscRing;

static_assert(!std::is_copy_constructible_v<SpscRing<int>>);
static_assert(!std::is_move_constructible_v<SpscRing<int>>);
static_assert(!std::is_copy_assignable_v<SpscRing<int>>);
static_assert(!std::is_move_assignable_v<SpscRing<int>>);

TEST_CASE("a ring of capacity zero or beyond the limit is refused", "[rt]") {
  CHECK_THROWS_AS(SpscRing<int>(0), std::invalid_argument);
  CHECK_THROWS_AS(SpscRing<int>(dl::rt::max_ring_capacity + 1), std::invalid_argument);
  CHECK_THROWS_WITH(SpscRing<int>(0), Catch::Contains("got 0"));
}

TEST_CASE("a ring holds exactly its capacity, then drops and counts", "[rt]") {
  for (std::size_t capacity : {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{64}}) {
    SpscRing<int> ring(capacity);
    CHECK(ring.capacity() == capacity);
    CHECK(ring.write_available() == capacity);
    for (std::size_t i = 0; i < capacity; ++i) REQUIRE(ring.try_push(static_cast<int>(i)));
    CHECK(ring.write_available() == 0);
    CHECK(ring.read_available() == capacity);
    CHECK_FALSE(ring.try_push(-1));
    CHECK_FALSE(ring.try_push(-2));
    CHECK(ring.dropped() == 2);
    CHECK(ring.pushed() == capacity);
    // The dropped items are the new ones (discard-new): the ring still holds 0..capacity-1.
    std::vector<int> out(capacity + 3, -100);
    REQUIRE(ring.pop_bulk(out) == capacity);
    for (std::size_t i = 0; i < capacity; ++i) CHECK(out[i] == static_cast<int>(i));
    CHECK(out[capacity] == -100);
    CHECK(ring.popped() == capacity);
    int x = 0;
    CHECK_FALSE(ring.try_pop(x));
  }
}

TEST_CASE("bulk push stores the leading items that fit and counts the rest", "[rt]") {
  SpscRing<int> ring(5);
  const std::array<int, 3> first{1, 2, 3};
  CHECK(ring.push_bulk(first) == 3);
  const std::array<int, 4> second{4, 5, 6, 7};
  CHECK(ring.push_bulk(second) == 2);
  CHECK(ring.dropped() == 2);
  CHECK(ring.pushed() == 5);
  CHECK(ring.push_bulk(std::span<const int>{}) == 0);
  CHECK(ring.dropped() == 2);
  std::array<int, 8> out{};
  REQUIRE(ring.pop_bulk(out) == 5);
  CHECK(std::vector<int>(out.begin(), out.begin() + 5) == std::vector<int>{1, 2, 3, 4, 5});
}

TEST_CASE("the ring wraps around its end many times without losing order", "[rt]") {
  SpscRing<std::uint32_t> ring(3);
  std::uint32_t next_in = 0;
  std::uint32_t next_out = 0;
  std::array<std::uint32_t, 2> out{};
  for (int round = 0; round < 1000; ++round) {
    // Push 1..3 items, then drain in chunks of at most 2: the indices walk round the 4-slot
    // internal buffer at every offset, and pops straddle the wrap point.
    const int count = round % 3 + 1;
    for (int i = 0; i < count; ++i) REQUIRE(ring.try_push(next_in++));
    while (ring.read_available() > 0) {
      const std::size_t n = ring.pop_bulk(out);
      for (std::size_t i = 0; i < n; ++i) REQUIRE(out[i] == next_out++);
    }
  }
  CHECK(next_out == next_in);
  CHECK(ring.dropped() == 0);
}

TEST_CASE("two threads: every frame arrives once and in order, drops are counted, not lost", "[rt][threads]") {
  constexpr std::uint64_t total = 2'000'000;
  dl::rt::SpscRing<dl::can::CanFrame> ring(1024);
  std::vector<std::uint64_t> dropped_seqs;  // written by the producer only, read after join

  std::thread producer([&] {
    dl::can::CanFrame frame{};
    frame.len = 8;
    for (std::uint64_t seq = 0; seq < total; ++seq) {
      frame.timestamp_ns = static_cast<std::int64_t>(seq);
      frame.id = static_cast<std::uint32_t>(seq & 0x7FFU);
      std::memcpy(frame.data.data(), &seq, sizeof seq);
      if (!ring.try_push(frame)) {
        // Record which sequence numbers were dropped so the consumer's view can be checked
        // exactly; a full ring is expected now and then because the consumer is slowed below.
        dropped_seqs.push_back(seq);
      }
    }
  });

  std::vector<std::uint64_t> received;
  received.reserve(total);
  std::uint64_t bad_payload = 0;
  std::array<dl::can::CanFrame, 64> batch{};
  std::uint64_t rounds = 0;
  while (received.size() + ring.dropped() < total || ring.read_available() > 0) {
    const std::size_t n = ring.pop_bulk(batch);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t seq = 0;
      std::memcpy(&seq, batch[i].data.data(), sizeof seq);
      if (static_cast<std::uint64_t>(batch[i].timestamp_ns) != seq || batch[i].id != (seq & 0x7FFU)) ++bad_payload;
      received.push_back(seq);
    }
    // Every so often stall the consumer so the producer meets a full ring.
    if (++rounds % 4096 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  producer.join();

  CHECK(bad_payload == 0);
  CHECK(ring.dropped() == dropped_seqs.size());
  CHECK(received.size() + dropped_seqs.size() == total);
  CHECK(ring.pushed() == received.size());
  CHECK(ring.popped() == received.size());
  // Merge check: received and dropped together are exactly 0..total-1, received in order.
  std::size_t r = 0;
  std::size_t d = 0;
  std::uint64_t mismatches = 0;
  for (std::uint64_t seq = 0; seq < total; ++seq) {
    if (r < received.size() && received[r] == seq) {
      ++r;
    } else if (d < dropped_seqs.size() && dropped_seqs[d] == seq) {
      ++d;
    } else {
      ++mismatches;
    }
  }
  CHECK(mismatches == 0);
  CHECK(r == received.size());
}

TEST_CASE("two threads with a ring large enough: nothing is dropped", "[rt][threads]") {
  constexpr std::uint64_t total = 200'000;
  SpscRing<std::uint64_t> ring(total);
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t seq = 0; seq < total; ++seq) ring.try_push(seq);
    done.store(true, std::memory_order_release);
  });
  std::uint64_t expected = 0;
  std::uint64_t out_of_order = 0;
  std::array<std::uint64_t, 256> batch{};
  while (!done.load(std::memory_order_acquire) || ring.read_available() > 0) {
    const std::size_t n = ring.pop_bulk(batch);
    for (std::size_t i = 0; i < n; ++i) {
      if (batch[i] != expected) ++out_of_order;
      expected = batch[i] + 1;
    }
  }
  producer.join();
  CHECK(out_of_order == 0);
  CHECK(expected == total);
  CHECK(ring.dropped() == 0);
  CHECK(ring.popped() == total);
}

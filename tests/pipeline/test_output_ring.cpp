// The pipeline's fixed-capacity output FIFO: discard-new when full, nothing when never reserved.
#include <catch2/catch.hpp>

#include "pipeline/pipeline.hpp"

using dl::pipeline::OutputRing;

TEST_CASE("OutputRing: a ring that was never reserved refuses a push instead of dividing by zero") {
  OutputRing<int> ring;
  int out = -1;
  CHECK_FALSE(ring.push(7));
  CHECK_FALSE(ring.pop(out));
  CHECK(out == -1);
}

TEST_CASE("OutputRing: FIFO order, full ring keeps the oldest and refuses the new, wraps around") {
  OutputRing<int> ring;
  ring.reserve(3);
  CHECK(ring.push(1));
  CHECK(ring.push(2));
  CHECK(ring.push(3));
  CHECK_FALSE(ring.push(4));  // discard-new
  int out = 0;
  REQUIRE(ring.pop(out));
  CHECK(out == 1);
  CHECK(ring.push(5));
  for (const int expected : {2, 3, 5}) {
    REQUIRE(ring.pop(out));
    CHECK(out == expected);
  }
  CHECK_FALSE(ring.pop(out));
}

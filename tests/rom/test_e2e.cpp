// test_e2e.cpp — CRC-8 SAE J1850 against its published check values (AUTOSAR SWS CRC Library,
// Crc_CalculateCRC8 examples; crc8_reference.py recomputes them bit by bit) and the profile-1-style
// protect/check behaviour, case by case.
#include <catch2/catch.hpp>

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "can/e2e.hpp"
#include "counting_new.hpp"

using dl::can::E2eChecker;
using dl::can::E2eLayout;
using dl::can::E2eStatus;

namespace {
std::uint8_t crc_of(const std::vector<std::uint8_t>& v) { return dl::can::crc8_sae_j1850(v); }
}  // namespace

TEST_CASE("CRC-8 SAE J1850: check value and the AUTOSAR Crc_CalculateCRC8 table") {
  const std::string_view check = "123456789";
  const std::vector<std::uint8_t> check_bytes(check.begin(), check.end());
  CHECK(crc_of(check_bytes) == 0x4B);
  CHECK(crc_of({0x00, 0x00, 0x00, 0x00}) == 0x59);
  CHECK(crc_of({0xF2, 0x01, 0x83}) == 0x37);
  CHECK(crc_of({0x0F, 0xAA, 0x00, 0x55}) == 0x79);
  CHECK(crc_of({0x00, 0xFF, 0x55, 0x11}) == 0xB8);
  CHECK(crc_of({0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}) == 0xCB);
  CHECK(crc_of({0x92, 0x6B, 0x55}) == 0x8C);
  CHECK(crc_of({0xFF, 0xFF, 0xFF, 0xFF}) == 0x74);
}

TEST_CASE("CRC-8 chaining equals one pass over the concatenation") {
  const std::vector<std::uint8_t> a{0x33, 0x22, 0x55, 0xAA}, b{0xBB, 0xCC, 0xDD, 0xEE, 0xFF};
  CHECK(dl::can::crc8_sae_j1850(b, dl::can::crc8_sae_j1850(a)) == 0xCB);
}

TEST_CASE("E2E CRC covers the data id low byte first, then the payload without the CRC byte") {
  std::array<std::uint8_t, 8> p{0x00, 0x31, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77};
  CHECK(dl::can::e2e_crc(0x06D0, p, 0) == 0x80);  // crc8_reference.py
  p[0] = 0xAB;                                    // the CRC byte itself is not covered
  CHECK(dl::can::e2e_crc(0x06D0, p, 0) == 0x80);
  CHECK(dl::can::e2e_crc(0xD006, p, 0) != 0x80);  // byte order of the id matters
  p[7] ^= 0x01;
  CHECK(dl::can::e2e_crc(0x06D0, p, 0) != 0x80);
}

TEST_CASE("E2E protect writes the counter nibble and the CRC, leaves the other bits") {
  std::array<std::uint8_t, 8> p{0, 0xA0, 1, 2, 3, 4, 5, 6};
  const E2eLayout layout{0, 1, false};
  REQUIRE(dl::can::e2e_protect(0x1234, layout, 7, p));
  CHECK(p[1] == 0xA7);
  CHECK(dl::can::e2e_counter(layout, p) == 7);
  CHECK(p[0] == dl::can::e2e_crc(0x1234, p, 0));
  REQUIRE(dl::can::e2e_protect(0x1234, layout, 16, p));  // taken mod 15
  CHECK(dl::can::e2e_counter(layout, p) == 1);
  CHECK_FALSE(dl::can::e2e_protect(0x1234, E2eLayout{0, 0, false}, 1, p));  // CRC and counter collide
  CHECK_FALSE(dl::can::e2e_protect(0x1234, E2eLayout{9, 1, false}, 1, p));  // outside the payload
  const E2eLayout high{7, 6, true};
  REQUIRE(dl::can::e2e_protect(0x1234, high, 5, p));
  CHECK(p[6] == 0x55);  // the low nibble (5) kept, the counter in the high one
}

namespace {
// One frame with `counter`, protected for data id 0x0102; `corrupt` flips a payload bit after.
std::array<std::uint8_t, 8> frame(std::uint8_t counter, bool corrupt = false) {
  std::array<std::uint8_t, 8> p{0, 0, 0x10, 0x20, 0x30, 0x40, 0x50, 0x60};
  REQUIRE(dl::can::e2e_protect(0x0102, E2eLayout{}, counter, p));
  if (corrupt) p[5] ^= 0x04;
  return p;
}
// A counter nibble written directly (15 is never sent by protect), CRC recomputed.
std::array<std::uint8_t, 8> raw_counter_frame(std::uint8_t nibble) {
  std::array<std::uint8_t, 8> p{0, nibble, 0x10, 0x20, 0x30, 0x40, 0x50, 0x60};
  p[0] = dl::can::e2e_crc(0x0102, p, 0);
  return p;
}
std::vector<std::array<std::uint8_t, 8>> restart_frames() {
  std::vector<std::array<std::uint8_t, 8>> v{frame(10)};
  for (std::uint8_t c = 0; c <= 11; ++c) v.push_back(frame(c));
  return v;
}
std::vector<E2eStatus> restart_verdicts() {
  std::vector<E2eStatus> v{E2eStatus::first};
  v.insert(v.end(), 10, E2eStatus::wrong_sequence);
  v.push_back(E2eStatus::repeated);
  v.push_back(E2eStatus::ok);
  return v;
}
}  // namespace

TEST_CASE("E2E check: the profile-1 verdicts, case by case") {
  struct Case {
    const char* what;
    std::vector<std::array<std::uint8_t, 8>> frames;
    std::vector<E2eStatus> expect;
  };
  const std::vector<Case> cases{
      {"in sequence", {frame(0), frame(1), frame(2)}, {E2eStatus::first, E2eStatus::ok, E2eStatus::ok}},
      {"wraps after 14", {frame(13), frame(14), frame(0)}, {E2eStatus::first, E2eStatus::ok, E2eStatus::ok}},
      {"repeated", {frame(3), frame(3), frame(4)}, {E2eStatus::first, E2eStatus::repeated, E2eStatus::ok}},
      {"one lost", {frame(3), frame(5), frame(6)}, {E2eStatus::first, E2eStatus::ok_some_lost, E2eStatus::ok}},
      {"lost across the wrap", {frame(14), frame(1)}, {E2eStatus::first, E2eStatus::ok_some_lost}},
      {"too many lost", {frame(3), frame(9)}, {E2eStatus::first, E2eStatus::wrong_sequence}},
      {"backwards", {frame(5), frame(4)}, {E2eStatus::first, E2eStatus::wrong_sequence}},
      {"counter 15 is never valid", {frame(14), raw_counter_frame(15)}, {E2eStatus::first, E2eStatus::wrong_sequence}},
      {"crc error leaves the state",
       {frame(1), frame(2, true), frame(2)},
       {E2eStatus::first, E2eStatus::crc_error, E2eStatus::ok}},
      {"crc error before the first", {frame(1, true), frame(1)}, {E2eStatus::crc_error, E2eStatus::first}},
      // One corrupted counter: the frame is rejected, the next is one step further than the
      // last accepted and the widened tolerance (P1) takes it: one wrong_sequence, no more.
      {"one corrupted counter",
       {frame(1), frame(2), frame(10), frame(3), frame(4)},
       {E2eStatus::first, E2eStatus::ok, E2eStatus::wrong_sequence, E2eStatus::ok, E2eStatus::ok}},
      // A sender restarting at 0 is accepted again once its counter comes round past the
      // last accepted value (10): ten rejected, 10 itself repeated, 11 accepted.
      {"sender restart resynchronises", restart_frames(), restart_verdicts()},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    E2eChecker checker(2);
    REQUIRE(c.frames.size() == c.expect.size());
    for (std::size_t i = 0; i < c.frames.size(); ++i) {
      INFO("frame " << i);
      CHECK(checker.check(0x0102, E2eLayout{}, c.frames[i]) == c.expect[i]);
    }
  }
}

TEST_CASE("E2E check: another data id is a CRC error") {
  E2eChecker checker;
  CHECK(checker.check(0x0103, E2eLayout{}, frame(0)) == E2eStatus::crc_error);
  CHECK(checker.check(0x0102, E2eLayout{}, frame(0)) == E2eStatus::first);
}

TEST_CASE("E2E sender counts 0..14 and protect/check allocate nothing") {
  dl::can::E2eSender sender;
  E2eChecker checker(1);
  std::array<std::uint8_t, 8> p{};
  bool all_protected = true;
  counting_new::arm(true);
  std::size_t ok = 0;
  for (int i = 0; i < 40; ++i) {
    all_protected = sender.protect(0x0102, E2eLayout{}, p) && all_protected;
    ok += checker.check(0x0102, E2eLayout{}, p) == E2eStatus::ok ? 1U : 0U;
  }
  counting_new::arm(false);
  CHECK(counting_new::count() == 0);
  CHECK(all_protected);
  CHECK(ok == 39);
  CHECK(sender.next_counter == 40 % 15);
}

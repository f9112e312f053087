// The ROM journal (rom/rom_journal.hpp): bounded buckets, oldest overwritten and counted,
// entries back in append order, append allocation-free; replayed it rebuilds the store.
#include <catch2/catch.hpp>

#include <random>
#include <vector>

#include "counting_new.hpp"
#include "rom/rom_journal.hpp"
#include "rom/rom_store.hpp"

using dl::estimate::EventKind;
using dl::estimate::Lockup;
using dl::rom::RomEntry;
using dl::rom::RomJournal;

namespace {

// A varied sequence over gears, kinds and lock-up states; entry i has freq_hz = i + 1 so order
// and identity can be read back.
std::vector<RomEntry> sequence(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<RomEntry> out;
  for (std::size_t i = 0; i < n; ++i) {
    const int gear = 1 + static_cast<int>(rng() % 4);
    const double x = static_cast<double>(i + 1);
    if (rng() % 3 == 0) {
      out.push_back(dl::rom::lash_entry(gear, 2.0 + 0.01 * x, 0.3, 100.0 + x, 80.0));
    } else {
      out.push_back(dl::rom::shuffle_entry(gear, rng() % 2 ? EventKind::tip_in : EventKind::tip_out,
                                           rng() % 2 ? Lockup::locked : Lockup::open, x, 0.1, 10.0));
    }
  }
  return out;
}

}  // namespace

TEST_CASE("rom journal: below capacity it gives back every entry in append order", "[rom][journal]") {
  const std::vector<RomEntry> in = sequence(300, 1);
  RomJournal j({64, 64});
  for (const RomEntry& e : in) REQUIRE(j.append(e));
  CHECK(j.size() == in.size());
  CHECK(j.entries() == in);
  CHECK(j.overwritten() == 0);
}

TEST_CASE("rom journal: a full bucket overwrites its oldest, counted, other buckets keep theirs", "[rom][journal]") {
  RomJournal j({4, 2});
  std::vector<RomEntry> in;
  for (int i = 0; i < 10; ++i) in.push_back(dl::rom::shuffle_entry(3, EventKind::tip_in, Lockup::locked, i, 0.1, 1));
  in.push_back(dl::rom::shuffle_entry(5, EventKind::tip_out, Lockup::open, 99, 0.1, 1));  // another bucket
  for (int i = 0; i < 3; ++i) in.push_back(dl::rom::lash_entry(3, i, 0.5, 100, 80));
  for (const RomEntry& e : in) j.append(e);
  // Slow reference: per bucket the last `capacity` of its entries, in the original order.
  std::vector<RomEntry> want;
  for (std::size_t i = 0; i < in.size(); ++i) {
    std::size_t later = 0;
    for (std::size_t k = i + 1; k < in.size(); ++k)
      later += RomJournal::bucket_of(in[k]) == RomJournal::bucket_of(in[i]);
    const std::size_t cap = in[i].kind == dl::rom::EntryKind::lash ? 2 : 4;
    if (later < cap) want.push_back(in[i]);
  }
  CHECK(j.entries() == want);
  CHECK(j.size() == 4 + 1 + 2);
  CHECK(j.overwritten() == 6 + 1);
  CHECK(j.appended() == in.size());
}

TEST_CASE("rom journal: entries no state file may hold are refused and counted", "[rom][journal]") {
  RomJournal j;
  CHECK_FALSE(j.append(dl::rom::lash_entry(0, 1, 1, 1, 1)));
  CHECK_FALSE(j.append(dl::rom::lash_entry(dl::config::max_gears + 1, 1, 1, 1, 1)));
  CHECK_FALSE(j.append(dl::rom::shuffle_entry(2, EventKind::tip_in, Lockup::locked, NAN, 0.1, 1)));
  CHECK_FALSE(j.append(dl::rom::lash_entry(2, 1, INFINITY, 1, 1)));
  CHECK(j.refused() == 4);
  CHECK(j.size() == 0);
  CHECK(j.append(dl::rom::lash_entry(dl::config::max_gears, 1, 1, 1, 1)));
}

TEST_CASE("rom journal: capacities are clamped into range and reported", "[rom][journal]") {
  RomJournal j;
  CHECK_FALSE(j.configure({0, 1'000'000}));
  CHECK(j.config().shuffle_per_bucket == 1);
  CHECK(j.config().lash_per_gear == RomJournal::max_per_bucket);
  CHECK(j.configure({256, 256}));
}

TEST_CASE("rom journal: append and for_each allocate nothing", "[rom][journal][alloc]") {
  const std::vector<RomEntry> in = sequence(2000, 2);
  RomJournal j({16, 16});
  double sum = 0.0;
  counting_new::arm(true);
  for (const RomEntry& e : in) j.append(e);
  j.for_each([&](const RomEntry& e) { sum += e.freq_hz; });
  counting_new::arm(false);
  CHECK(counting_new::count() == 0);
  CHECK(sum > 0.0);
}

TEST_CASE("rom journal: replaying a full journal into a fresh store gives the store fed directly", "[rom][journal]") {
  // With room for everything the replay is exact: same inputs in the same order.
  std::vector<RomEntry> in = sequence(400, 3);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (RomEntry& e : in) {  // realistic values, so the statistics have something to screen
    e.freq_hz = 4.0 + e.gear + noise(rng);
    e.lash_deg = 2.0 + noise(rng);
  }
  RomJournal j({256, 256});
  dl::rom::RomStore direct, replayed;
  for (const RomEntry& e : in) {
    direct.add(e);
    j.append(e);
  }
  for (const RomEntry& e : j.entries()) replayed.add(e);
  for (int g = 1; g <= 4; ++g) {
    const auto a = direct.snapshot().of(g), b = replayed.snapshot().of(g);
    CHECK(a.ti.freq_hz == b.ti.freq_hz);
    CHECK(a.to_open.zeta == b.to_open.zeta);
    CHECK(a.lash.lash_deg == b.lash.lash_deg);
    CHECK(a.lash.n == b.lash.n);
    CHECK(a.ti.n == b.ti.n);
  }
}

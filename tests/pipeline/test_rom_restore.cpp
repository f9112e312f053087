// The ROM store rebuilt from its inputs (issue 9, State): the entries a run's events offered to
// the store, replayed into a fresh pipeline, give the same ROM JSON byte for byte; a restart
// half way (first half restored, the rest of the recording pushed) too.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include "can/candump.hpp"
#include "pipeline/pipeline_json.hpp"
#include "pipeline_helpers.hpp"

namespace {

const std::vector<dl::can::CanFrame>& mixed_drive() {
  static const std::vector<dl::can::CanFrame> frames = [] {
    dl::can::CandumpReader reader(pipeline_test::source_dir + "/data/recordings/mixed_drive.log.xz");
    std::vector<dl::can::CanFrame> out;
    dl::can::CanFrame f;
    while (reader.next(f)) out.push_back(f);
    REQUIRE(reader.error_count() == 0);
    return out;
  }();
  return frames;
}

const pipeline_test::Analysis& original() {
  static const pipeline_test::Analysis a = pipeline_test::analyse(mixed_drive(), pipeline_test::analyzer().pipeline);
  return a;
}

std::vector<dl::rom::RomEntry> entries_of(const std::vector<dl::pipeline::EventResult>& events, std::size_t from,
                                          std::size_t to) {
  std::vector<dl::rom::RomEntry> out;
  for (std::size_t i = from; i < to; ++i) {
    if (events[i].in_rom_shuffle) out.push_back(events[i].rom_shuffle_entry);
    if (events[i].in_rom_lash) out.push_back(events[i].rom_lash_entry);
  }
  return out;
}

std::string rom_text(const dl::rom::RomSnapshot& s) { return dl::pipeline::rom_json(s).dump(); }

}  // namespace

TEST_CASE("rom restore: the entries of every event rebuild the ROM JSON exactly", "[pipeline][rom][state]") {
  const pipeline_test::Analysis& a = original();
  const std::vector<dl::rom::RomEntry> entries = entries_of(a.events, 0, a.events.size());
  // The mixed drive offers both kinds (12 entries when this was written).
  REQUIRE(entries.size() >= 8);
  const auto lash = std::count_if(entries.begin(), entries.end(),
                                  [](const dl::rom::RomEntry& e) { return e.kind == dl::rom::EntryKind::lash; });
  REQUIRE(lash >= 1);
  REQUIRE(static_cast<std::size_t>(lash) < entries.size());
  const dl::can::Codec codec(pipeline_test::analyzer().dbc);
  dl::pipeline::Pipeline fresh(codec, pipeline_test::analyzer().pipeline);
  CHECK(rom_text(fresh.rom()) != rom_text(a.rom));  // the check below can fail
  const std::size_t taken = fresh.restore_rom(entries);
  const auto& d = a.diagnostics;
  CHECK(taken == d.rom_shuffle_accepted + d.rom_shuffle_pending + d.rom_lash_accepted + d.rom_lash_pending);
  CHECK(rom_text(fresh.rom()) == rom_text(a.rom));
  // The entry carries what the event reports.
  for (const auto& e : a.events) {
    if (!e.in_rom_shuffle) continue;
    CHECK(e.rom_shuffle_entry.freq_hz == e.shuffle.freq_hz);
    CHECK(e.rom_shuffle_entry.gear == e.event.gear);
  }
}

TEST_CASE("rom restore: a partial replay differs, and nothing is restored after the first frame",
          "[pipeline][rom][state]") {
  const pipeline_test::Analysis& a = original();
  std::vector<dl::rom::RomEntry> entries = entries_of(a.events, 0, a.events.size());
  const dl::can::Codec codec(pipeline_test::analyzer().dbc);
  dl::pipeline::Pipeline reordered(codec, pipeline_test::analyzer().pipeline);
  entries.pop_back();
  reordered.restore_rom(entries);
  CHECK(rom_text(reordered.rom()) != rom_text(a.rom));

  dl::pipeline::Pipeline late(codec, pipeline_test::analyzer().pipeline);
  late.push(mixed_drive().front());
  CHECK(late.restore_rom(entries) == 0);
  CHECK(rom_text(late.rom()) == rom_text(dl::pipeline::Pipeline(codec, pipeline_test::analyzer().pipeline).rom()));
}

TEST_CASE("rom restore: a restart half way (first half restored, the rest pushed) gives the same ROM",
          "[pipeline][rom][state]") {
  const pipeline_test::Analysis& a = original();
  const std::size_t k = a.events.size() / 2;
  REQUIRE(k >= 2);
  // Restart between event k-1 and event k, as a power cut between two events would.
  const std::int64_t cut_ns = a.events[k - 1].event.t_ns + (a.events[k].event.t_ns - a.events[k - 1].event.t_ns) / 2;
  std::vector<dl::can::CanFrame> rest;
  std::copy_if(mixed_drive().begin(), mixed_drive().end(), std::back_inserter(rest),
               [&](const dl::can::CanFrame& f) { return f.timestamp_ns >= cut_ns; });
  const dl::can::Codec codec(pipeline_test::analyzer().dbc);
  dl::pipeline::Pipeline p(codec, pipeline_test::analyzer().pipeline);
  p.restore_rom(entries_of(a.events, 0, k));
  std::vector<dl::pipeline::EventResult> after;
  dl::pipeline::EventResult e;
  dl::pipeline::VdvWindowResult w;
  for (const auto& f : rest) {
    p.push(f);
    while (p.pop_event(e)) after.push_back(e);
    while (p.pop_window(w)) {
    }
  }
  p.finish();
  while (p.pop_event(e)) after.push_back(e);
  // The events after the cut are found again with the same estimates (the detector and the
  // filters settle well before the next event) ...
  REQUIRE(after.size() == a.events.size() - k);
  for (std::size_t i = 0; i < after.size(); ++i) {
    INFO("event " << k + i);
    CHECK(after[i].event.t_ns == a.events[k + i].event.t_ns);
    CHECK(after[i].rom_shuffle_entry == a.events[k + i].rom_shuffle_entry);
    CHECK(after[i].rom_lash_entry == a.events[k + i].rom_lash_entry);
  }
  // ... so the store ends exactly where the uninterrupted run ended.
  CHECK(rom_text(p.rom()) == rom_text(a.rom));
}

// test_rom_frames.cpp — snapshot -> frames -> RomTable through the ROM DBC: every gear and
// lock-up state within the DBC's resolution, not-available for NaN / out of range / withheld,
// id and data-id remaps, CRC and counter verdicts, and no allocation per frame.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "counting_new.hpp"
#include "rom/rom_frames.hpp"
#include "rom_fixture.hpp"

using dl::can::CanFrame;
using dl::estimate::EventKind;
using dl::rom::RomFrameDecoder;
using dl::rom::RomFrameEncoder;
using dl::rom::RomMessage;
using dl::rom::RomTable;
using rom_fixture::rom_dbc;

namespace {

constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();

// Every page of the snapshot as frames, in a fixed order.
std::vector<CanFrame> encode_all(RomFrameEncoder& enc, const dl::rom::RomSnapshot& s) {
  std::vector<CanFrame> out;
  for (int g = 1; g <= 10; ++g) {
    const auto& gp = s.of(g);
    CanFrame f;
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, g, false, gp.ti, true, f));
    out.push_back(f);
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, g, true, gp.ti_open, true, f));
    out.push_back(f);
    REQUIRE(enc.encode_shuffle(EventKind::tip_out, g, false, gp.to, true, f));
    out.push_back(f);
    REQUIRE(enc.encode_shuffle(EventKind::tip_out, g, true, gp.to_open, true, f));
    out.push_back(f);
    REQUIRE(enc.encode_lash(g, gp.lash, true, f));
    out.push_back(f);
    REQUIRE(enc.encode_stiffness(g, gp.lash, true, f));
    out.push_back(f);
  }
  return out;
}

void check_shuffle(const dl::rom::ShuffleEntry& e, const dl::rom::ShuffleParams& p) {
  REQUIRE(e.received);
  CHECK(dl::can::usable(e.status));
  REQUIRE(e.freq_hz.available);
  CHECK(std::abs(e.freq_hz.value - p.freq_hz) <= 0.0005 + 1e-12);     // half of 0.001 Hz
  CHECK(std::abs(e.freq_hz.value - p.freq_hz) <= 0.001 * p.freq_hz);  // better than 0.1 %
  REQUIRE(e.zeta.available);
  CHECK(std::abs(e.zeta.value - p.zeta) <= 0.0005 + 1e-12);
  CHECK(e.events.value == static_cast<double>(p.n));
  REQUIRE(e.freq_ci95_rel_pct.available);
  CHECK(std::abs(e.freq_ci95_rel_pct.value - 2.0) <= 0.05 + 1e-9);
  CHECK(e.converged == p.converged);
}

}  // namespace

TEST_CASE("ROM DBC binds: five messages, 8-byte classic frames, default ids 0x6D0..0x6D4") {
  RomFrameEncoder enc(rom_dbc());
  for (std::size_t i = 0; i < dl::rom::rom_message_count; ++i) {
    const auto& b = enc.binding(static_cast<RomMessage>(i));
    CHECK(b.id == 0x6D0 + i);
    CHECK_FALSE(b.extended);
    CHECK(b.data_id == 0x6D0 + i);
    CHECK(b.layout.crc_byte == 0);
    CHECK(b.layout.counter_byte == 1);
    CHECK_FALSE(b.layout.counter_high_nibble);
  }
}

TEST_CASE("ROM frames round trip: every gear and lock-up state within resolution") {
  const dl::rom::RomSnapshot s = rom_fixture::full_snapshot();
  RomFrameEncoder enc(rom_dbc());
  RomFrameDecoder dec(rom_dbc());
  RomTable table;
  for (const CanFrame& f : encode_all(enc, s)) REQUIRE(dec.decode(f, table).has_value());
  for (int g = 1; g <= 10; ++g) {
    INFO("gear " << g);
    const auto gi = static_cast<std::size_t>(g - 1);
    const auto& gp = s.of(g);
    check_shuffle(table.ti[gi][0], gp.ti);
    check_shuffle(table.ti[gi][1], gp.ti_open);
    check_shuffle(table.to[gi][0], gp.to);
    check_shuffle(table.to[gi][1], gp.to_open);
    const auto& l = table.lash[gi];
    REQUIRE(l.lash_deg.available);
    CHECK(std::abs(l.lash_deg.value - gp.lash.lash_deg) <= 0.005 + 1e-12);  // 0.01 deg steps
    CHECK(l.events.value == static_cast<double>(gp.lash.n));
    CHECK(std::abs(l.ci95_rel_pct.value - 3.0) <= 0.05 + 1e-9);
    CHECK(std::abs(l.birge_ratio.value - 1.35) <= 0.025 + 1e-9);
    CHECK(l.converged);
    const auto& k = table.stiffness[gi];
    REQUIRE(k.k_drive_nm_per_deg.available);
    CHECK(std::abs(k.k_drive_nm_per_deg.value - gp.lash.k_drive_nm_per_deg) <= 0.001 * gp.lash.k_drive_nm_per_deg);
    CHECK(std::abs(k.k_coast_nm_per_deg.value - gp.lash.k_coast_nm_per_deg) <= 0.0025 + 1e-9);
  }
  for (std::size_t i = 0; i < dl::rom::rom_message_count; ++i) {
    const auto& c = dec.counts(static_cast<RomMessage>(i));
    CHECK(c.crc_errors == 0);
    CHECK(c.sequence_errors == 0);
    CHECK(c.frames == (i == 4 ? 0U : (i < 2 ? 20U : 10U)));
    CHECK(c.applied == c.frames);
  }
}

TEST_CASE("ROM frames: NaN, infinity, out of range and withheld go out as not available") {
  RomFrameEncoder enc(rom_dbc());
  RomFrameDecoder dec(rom_dbc());
  RomTable table;
  auto p = rom_fixture::shuffle(4.2, 0.08, 7);
  CanFrame f;
  SECTION("NaN frequency") {
    p.freq_hz = not_a_number;
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, 4, false, p, true, f));
    dec.decode(f, table);
    CHECK_FALSE(table.ti[3][0].freq_hz.available);
    CHECK(table.ti[3][0].zeta.available);  // the other fields stay
  }
  SECTION("zeta above the field's range is not clipped") {
    p.zeta = 1.5;
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, 4, false, p, true, f));
    dec.decode(f, table);
    CHECK_FALSE(table.ti[3][0].zeta.available);
    CHECK(table.ti[3][0].freq_hz.available);
  }
  SECTION("negative and infinite") {
    p.freq_hz = -1.0;
    p.zeta = std::numeric_limits<double>::infinity();
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, 4, false, p, true, f));
    dec.decode(f, table);
    CHECK_FALSE(table.ti[3][0].freq_hz.available);
    CHECK_FALSE(table.ti[3][0].zeta.available);
  }
  SECTION("withheld: every value not available, the page still received") {
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, 4, false, p, false, f));
    dec.decode(f, table);
    const auto& e = table.ti[3][0];
    CHECK(e.received);
    CHECK_FALSE(e.freq_hz.available);
    CHECK_FALSE(e.zeta.available);
    CHECK_FALSE(e.events.available);
    CHECK_FALSE(e.freq_ci95_rel_pct.available);
  }
  SECTION("lash beyond 81.9 deg and a NaN stiffness") {
    auto l = rom_fixture::lash(90.0, not_a_number, 20.0, 5);
    REQUIRE(enc.encode_lash(2, l, true, f));
    dec.decode(f, table);
    REQUIRE(enc.encode_stiffness(2, l, true, f));
    dec.decode(f, table);
    CHECK_FALSE(table.lash[1].lash_deg.available);
    CHECK_FALSE(table.stiffness[1].k_drive_nm_per_deg.available);
    CHECK(std::abs(table.stiffness[1].k_coast_nm_per_deg.value - 20.0) < 0.003);
  }
  SECTION("an event count saturates instead") {
    p.n = 5000;
    REQUIRE(enc.encode_shuffle(EventKind::tip_in, 4, false, p, true, f));
    dec.decode(f, table);
    CHECK(table.ti[3][0].events.value == 1022.0);
  }
  SECTION("gear outside 1..10 writes no frame") {
    CHECK_FALSE(enc.encode_shuffle(EventKind::tip_in, 0, false, p, true, f));
    CHECK_FALSE(enc.encode_lash(11, rom_fixture::lash(10, 20, 20, 5), true, f));
  }
}

TEST_CASE("ROM frames: drivability record round trip, missing figures not available") {
  RomFrameEncoder enc(rom_dbc());
  RomFrameDecoder dec(rom_dbc());
  RomTable table;
  CanFrame f;
  dl::rom::DrivabilityRecord r{dl::rom::DrivabilityType::to, 5, 0.8123, 1.2345, 0.1234, 2};
  REQUIRE(enc.encode_drivability(r, f));
  REQUIRE(dec.decode(f, table) == RomMessage::drivability);
  CHECK(table.last_event.type.value == 1.0);
  CHECK(table.last_event.gear.value == 5.0);
  CHECK(std::abs(table.last_event.vdv.value - 0.8123) <= 0.0005 + 1e-12);
  CHECK(std::abs(table.last_event.twvdv.value - 1.2345) <= 0.0005 + 1e-12);
  CHECK(std::abs(table.last_event.seat_accel_pp_g.value - 0.1234) <= 0.0005 + 1e-12);
  CHECK(table.last_event.lash_crossings.value == 2.0);
  r = {dl::rom::DrivabilityType::sb, 3, not_a_number, 40.0, not_a_number, -1};
  REQUIRE(enc.encode_drivability(r, f));
  dec.decode(f, table);
  CHECK(table.events_received == 2);
  CHECK_FALSE(table.last_event.vdv.available);
  CHECK_FALSE(table.last_event.twvdv.available);  // beyond 16.382
  CHECK_FALSE(table.last_event.seat_accel_pp_g.available);
  CHECK_FALSE(table.last_event.lash_crossings.available);
  CHECK(table.last_event.type.value == 2.0);
}

TEST_CASE("ROM frames: ids and data ids remap, the decoder must be told the same") {
  dl::rom::RomFramesConfig cfg;
  cfg.ids = {{"DL_RomShuffleTi", 0x18FF6D00, true}, {"DL_RomLash", 0x520, false}};
  cfg.data_ids = {{"DL_RomShuffleTi", 0xBEEF}};
  RomFrameEncoder enc(rom_dbc(), cfg);
  CanFrame f;
  REQUIRE(enc.encode_shuffle(EventKind::tip_in, 3, false, rom_fixture::shuffle(3.45, 0.09, 9), true, f));
  CHECK(f.id == 0x18FF6D00);
  CHECK(f.is_extended());
  CHECK(f.data[0] == dl::can::e2e_crc(0xBEEF, f.payload(), 0));
  CanFrame l;
  REQUIRE(enc.encode_lash(3, rom_fixture::lash(14.1, 30, 28, 8), true, l));
  CHECK(l.id == 0x520);
  CHECK_FALSE(l.is_extended());

  RomTable table;
  RomFrameDecoder plain(rom_dbc());  // default ids: the remapped frames are not its
  CHECK_FALSE(plain.decode(f, table).has_value());
  CHECK_FALSE(plain.decode(l, table).has_value());
  CHECK(plain.other_frames() == 2);

  dl::rom::RomFramesConfig ids_only = cfg;
  ids_only.data_ids.clear();  // right id, wrong data id: a CRC error
  RomFrameDecoder wrong(rom_dbc(), ids_only);
  CHECK(wrong.decode(f, table) == RomMessage::shuffle_ti);
  CHECK(wrong.counts(RomMessage::shuffle_ti).crc_errors == 1);
  CHECK_FALSE(table.ti[2][0].received);

  RomFrameDecoder right(rom_dbc(), cfg);
  CHECK(right.decode(f, table) == RomMessage::shuffle_ti);
  CHECK(right.decode(l, table) == RomMessage::lash);
  CHECK(std::abs(table.ti[2][0].freq_hz.value - 3.45) < 0.0006);
  CHECK(std::abs(table.lash[2].lash_deg.value - 14.1) < 0.006);

  dl::rom::RomFramesConfig clash;
  clash.ids = {{"DL_RomLash", 0x6D0, false}};
  CHECK_THROWS_WITH(RomFrameEncoder(rom_dbc(), clash), Catch::Contains("both have id 0x6D0"));
  dl::rom::RomFramesConfig unknown;
  unknown.ids = {{"DL_Nope", 0x100, false}};
  CHECK_THROWS_WITH(RomFrameEncoder(rom_dbc(), unknown), Catch::Contains("no message named 'DL_Nope'"));
}

TEST_CASE("ROM frames: a corrupt CRC is not applied, a skipped counter is counted") {
  RomFrameEncoder enc(rom_dbc());
  RomFrameDecoder dec(rom_dbc());
  RomTable table;
  CanFrame f;
  REQUIRE(enc.encode_shuffle(EventKind::tip_in, 5, false, rom_fixture::shuffle(5.0, 0.06, 9), true, f));
  dec.decode(f, table);
  CHECK(table.ti[4][0].status == dl::can::E2eStatus::first);
  REQUIRE(enc.encode_shuffle(EventKind::tip_in, 5, false, rom_fixture::shuffle(5.5, 0.06, 10), true, f));
  f.data[0] ^= 0xFF;
  dec.decode(f, table);
  CHECK(std::abs(table.ti[4][0].freq_hz.value - 5.0) < 0.0006);  // the corrupt value never lands
  CHECK(dec.counts(RomMessage::shuffle_ti).crc_errors == 1);
  for (int i = 0; i < 4; ++i)
    (void)enc.encode_shuffle(EventKind::tip_in, 5, false, rom_fixture::shuffle(5.6, 0.06, 10), true, f);
  dec.decode(f, table);  // counter advanced by 5 since the last accepted: wrong sequence, not applied
  CHECK(dec.counts(RomMessage::shuffle_ti).sequence_errors == 1);
  CHECK(table.ti[4][0].status == dl::can::E2eStatus::wrong_sequence);
  CHECK(std::abs(table.ti[4][0].freq_hz.value - 5.0) < 0.0006);
}

TEST_CASE("ROM frames: encoding and decoding allocate nothing") {
  const dl::rom::RomSnapshot s = rom_fixture::full_snapshot();
  RomFrameEncoder enc(rom_dbc());
  RomFrameDecoder dec(rom_dbc());
  RomTable table;
  CanFrame f;
  bool all = true;
  counting_new::arm(true);
  for (int g = 1; g <= 10; ++g) {
    all = enc.encode_shuffle(EventKind::tip_out, g, true, s.of(g).to_open, true, f) && all;
    all = dec.decode(f, table).has_value() && all;
    all = enc.encode_stiffness(g, s.of(g).lash, true, f) && all;
    all = dec.decode(f, table).has_value() && all;
  }
  counting_new::arm(false);
  CHECK(counting_new::count() == 0);
  CHECK(all);
}

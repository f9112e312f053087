// test_codec_api.cpp — the codec's contract beyond the corpus round trip: range and width errors
// that name message and signal, rounding, multiplexed encoding, short frames, frame lookup,
// and SignalSelection for the daemon.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "test_dbc_corpus.hpp"

using namespace dl::can;
using dl::can::test::corpus_db;

namespace {

Database parse_or_fail(const std::string& text) {
  DbcParseResult r = parse_dbc_string(text, "inline.dbc");
  if (!r.ok()) throw std::runtime_error(r.diagnostics.back().to_string());
  return std::move(*r.database);
}

std::vector<std::uint8_t> payload(const CanFrame& f) { return {f.data.begin(), f.data.begin() + f.len}; }

const char* const ranges_dbc =
    "BO_ 16 Ranges: 8 N\n"
    " SG_ U8 : 0|8@1+ (1,0) [0|0] \"\" N\n"
    " SG_ S8 : 8|8@1- (1,0) [0|0] \"\" N\n"
    " SG_ Tenth : 16|8@1+ (0.1,0) [0|0] \"\" N\n"
    " SG_ Neg : 24|8@1+ (-0.5,10) [0|0] \"\" N\n"
    " SG_ Ranged : 39|16@0- (0.01,250) [229.53|270.47] \"degK\" N\n";

}  // namespace

TEST_CASE("encode refuses out-of-range values with a message naming message and signal", "[codec][encode]") {
  const Codec codec(corpus_db("cantools/motohawk.dbc"));
  const MessageCodec* m = codec.find(0x1F0, false);
  REQUIRE(m != nullptr);
  const auto temp = static_cast<std::size_t>(m->signal_index("Temperature"));
  std::vector<double> values(m->signal_count(), 0.0);
  CanFrame f;

  values[temp] = 300;
  EncodeStatus st = m->encode(values, f);
  CHECK(st.code == EncodeErrc::above_maximum);
  CHECK(st.signal == temp);
  CHECK(m->describe(st) ==
        "message 'ExampleMessage' (0x1f0) signal 'Temperature': value 300 is above the maximum 270.47");

  values[temp] = 200;
  st = m->encode(values, f);
  CHECK(st.code == EncodeErrc::below_minimum);
  CHECK(m->describe(st).find("below the minimum 229.52") != std::string::npos);

  values[temp] = std::numeric_limits<double>::quiet_NaN();
  CHECK(m->encode(values, f).code == EncodeErrc::not_finite);

  // The bounds themselves encode, even when raw * factor + offset misses them by rounding noise.
  values[temp] = 2047 * 0.01 + 250;
  CHECK(m->encode(values, f).ok());
  values[temp] = 270.47;
  CHECK(m->encode(values, f).ok());
  values[temp] = 229.52;
  CHECK(m->encode(values, f).ok());

  const std::vector<double> too_few(1, 0.0);
  st = m->encode(too_few, f);
  CHECK(st.code == EncodeErrc::too_few_values);
  CHECK(m->describe(st) == "message 'ExampleMessage' (0x1f0): 1 values given for 3 signals");
}

TEST_CASE("raw width limits apply when the DBC gives no range, values round to the nearest raw", "[codec][encode]") {
  const Database db = parse_or_fail(ranges_dbc);
  const Codec codec(db);
  const MessageCodec& m = codec.messages().at(0);
  std::uint64_t raw = 0;
  struct Row {
    const char* signal;
    double physical;
    EncodeErrc code;
    std::int64_t raw;
  };
  const std::vector<Row> rows{
      {"U8", 255, EncodeErrc::ok, 255},
      {"U8", 255.4, EncodeErrc::ok, 255},
      {"U8", 255.5, EncodeErrc::raw_out_of_range, 0},
      {"U8", 256, EncodeErrc::raw_out_of_range, 0},
      {"U8", -1, EncodeErrc::raw_out_of_range, 0},
      {"U8", -0.4, EncodeErrc::ok, 0},
      {"S8", -128, EncodeErrc::ok, -128},
      {"S8", -129, EncodeErrc::raw_out_of_range, 0},
      {"S8", 127.4, EncodeErrc::ok, 127},
      {"S8", 128, EncodeErrc::raw_out_of_range, 0},
      {"Tenth", 0.26, EncodeErrc::ok, 3},
      {"Tenth", 0.24, EncodeErrc::ok, 2},
      {"Tenth", 25.5, EncodeErrc::ok, 255},
      {"Tenth", 25.56, EncodeErrc::raw_out_of_range, 0},
      {"Neg", 10, EncodeErrc::ok, 0},
      {"Neg", -117.5, EncodeErrc::ok, 255},
      {"Neg", 10.5, EncodeErrc::raw_out_of_range, 0},
      {"Ranged", 250.55, EncodeErrc::ok, 55},
      {"Ranged", 270.48, EncodeErrc::above_maximum, 0},
      {"U8", std::numeric_limits<double>::infinity(), EncodeErrc::not_finite, 0},
  };
  for (const auto& row : rows) {
    INFO(row.signal << " = " << row.physical);
    const auto i = static_cast<std::size_t>(m.signal_index(row.signal));
    const EncodeStatus st = m.to_raw(i, row.physical, raw);
    CHECK(st.code == row.code);
    if (st.ok()) CHECK(static_cast<std::int64_t>(raw) == row.raw);
    if (!st.ok()) {
      CHECK(m.describe(st).find("message 'Ranges' (0x10) signal '" + std::string(row.signal) + "'") == 0);
    }
  }
  CHECK(m.describe({EncodeErrc::raw_out_of_range, 0, 256.0}) ==
        "message 'Ranges' (0x10) signal 'U8': value 256 does not fit in 8 bits (unsigned)");
}

TEST_CASE("encode_raw checks the bit width and never wraps", "[codec][encode]") {
  const Database db = parse_or_fail(ranges_dbc);
  const MessageCodec m(db.messages[0]);
  CanFrame f;
  m.init_frame(f);
  CHECK(m.set_raw(f, 0, 255).ok());
  CHECK(m.set_raw(f, 0, 256).code == EncodeErrc::raw_out_of_range);
  CHECK(m.set_raw(f, 1, static_cast<std::uint64_t>(-1)).ok());        // S8 = -1, sign-extended
  CHECK(m.set_raw(f, 1, 0xFF).code == EncodeErrc::raw_out_of_range);  // 255 is not an 8-bit signed value
  CHECK(m.set_raw(f, 1, static_cast<std::uint64_t>(-129)).code == EncodeErrc::raw_out_of_range);
  CHECK(m.set_raw(f, 9, 0).code == EncodeErrc::bad_signal);
  CHECK(payload(f) == std::vector<std::uint8_t>{0xFF, 0xFF, 0, 0, 0, 0, 0, 0});
  // A failed write leaves the frame as it was.
  CHECK(m.set_raw(f, 0, 300).code == EncodeErrc::raw_out_of_range);
  CHECK(f.data[0] == 0xFF);
}

TEST_CASE("set_physical writes one signal and leaves the others' bits alone", "[codec][encode]") {
  const Codec codec(corpus_db("cantools/padding_bit_order.dbc"));
  const MessageCodec* m = codec.find(0x001, false);  // MSG0: A 6|15@0+, B 7|1@0+, C 38|15@0+, D 39|1@0+
  REQUIRE(m != nullptr);
  CanFrame f;
  m->init_frame(f);
  REQUIRE(m->set_physical(f, static_cast<std::size_t>(m->signal_index("B")), 1).ok());
  REQUIRE(m->set_physical(f, static_cast<std::size_t>(m->signal_index("A")), 713).ok());
  REQUIRE(m->set_physical(f, static_cast<std::size_t>(m->signal_index("C")), 713).ok());
  CHECK(payload(f) == std::vector<std::uint8_t>{0x82, 0xC9, 0, 0, 0x02, 0xC9, 0, 0});  // decode-cases row 8a
  REQUIRE(m->set_physical(f, static_cast<std::size_t>(m->signal_index("A")), 0).ok());
  CHECK(payload(f) == std::vector<std::uint8_t>{0x80, 0x00, 0, 0, 0x02, 0xC9, 0, 0});
}

TEST_CASE("multiplexed encode writes only the page the multiplexor selects", "[codec][encode][mux]") {
  const Codec codec(corpus_db("cantools/socialledge.dbc"));
  const MessageCodec* m = codec.find(200, false);
  REQUIRE(m != nullptr);
  std::vector<double> values(m->signal_count(), 0.0);
  const auto set = [&](const char* name, double v) { values[static_cast<std::size_t>(m->signal_index(name))] = v; };
  set("SENSOR_SONARS_mux", 1);
  set("SENSOR_SONARS_err_count", 2);
  set("SENSOR_SONARS_left", std::numeric_limits<double>::quiet_NaN());  // page 0: ignored, not an error
  set("SENSOR_SONARS_middle", 1e9);                                     // page 0: ignored
  set("SENSOR_SONARS_no_filt_left", 3.0);
  set("SENSOR_SONARS_no_filt_middle", 4.0);
  set("SENSOR_SONARS_no_filt_right", 5.0);
  set("SENSOR_SONARS_no_filt_rear", 6.0);
  CanFrame f;
  const EncodeStatus st = m->encode(values, f);
  INFO(m->describe(st));
  REQUIRE(st.ok());
  CHECK(payload(f) == std::vector<std::uint8_t>{0x21, 0x00, 0x1E, 0x80, 0x02, 0x32, 0xC0, 0x03});  // row 10b

  // An out-of-range value on the active page is still an error.
  set("SENSOR_SONARS_no_filt_rear", 1e9);
  CHECK(m->encode(values, f).code == EncodeErrc::raw_out_of_range);
}

TEST_CASE("nested multiplexors: a signal is present only when its whole chain is selected", "[codec][mux]") {
  const Codec codec(corpus_db("cantools/multiplex_2.dbc"));
  const MessageCodec* m = codec.find(0x0C00FEFE, true);  // Extended: S0 M, S1 m0M, S3 m0 under S1, S5 m1 under S0
  REQUIRE(m != nullptr);
  REQUIRE(m->name() == "Extended");
  const auto idx = [&](const char* name) { return static_cast<std::size_t>(m->signal_index(name)); };
  std::vector<SignalValue> out(m->signal_count());
  CanFrame f;
  m->init_frame(f);
  f.data[0] = 0x00;  // S0 = 0, S1 = 0 → S2 and S3 present
  m->decode(f, out);
  CHECK(out[idx("S1")].ok());
  CHECK(out[idx("S2")].ok());
  CHECK(out[idx("S3")].ok());
  CHECK(out[idx("S4")].status == SignalStatus::inactive);
  CHECK(out[idx("S5")].status == SignalStatus::inactive);
  f.data[0] = 0x20;  // S0 = 0, S1 = 2 → S4 present
  m->decode(f, out);
  CHECK(out[idx("S4")].ok());
  CHECK(out[idx("S3")].status == SignalStatus::inactive);
  f.data[0] = 0x21;  // S0 = 1: S1 is inactive, so S4 is too, whatever S1's bits say; S5 present
  m->decode(f, out);
  CHECK(out[idx("S1")].status == SignalStatus::inactive);
  CHECK(out[idx("S4")].status == SignalStatus::inactive);
  CHECK(out[idx("S5")].ok());
  CHECK(m->decode_signal(f, idx("S4")).status == SignalStatus::inactive);
  CHECK(m->decode_signal(f, idx("S5")).ok());
}

TEST_CASE("short frames decode the signals that fit and flag the rest", "[codec][decode]") {
  const Codec codec(corpus_db("cantools/motohawk.dbc"));
  const MessageCodec* m = codec.find(0x1F0, false);
  REQUIRE(m != nullptr);
  const std::vector<std::uint8_t> two_bytes{0xC0, 0x06};
  std::vector<SignalValue> out(m->signal_count());
  m->decode(two_bytes, out);
  CHECK(out[static_cast<std::size_t>(m->signal_index("Temperature"))].status == SignalStatus::absent);  // bytes 0..2
  CHECK(out[static_cast<std::size_t>(m->signal_index("AverageRadius"))].ok());
  CHECK(out[static_cast<std::size_t>(m->signal_index("AverageRadius"))].value == Approx(3.2));
  CHECK(out[static_cast<std::size_t>(m->signal_index("Enable"))].raw == 1);
  const std::vector<std::uint8_t> none;
  m->decode(none, out);
  for (const auto& v : out) CHECK(v.status == SignalStatus::absent);
  // Too small an output buffer is left untouched rather than overrun.
  std::vector<SignalValue> tiny(1);
  tiny[0].value = 42;
  m->decode(two_bytes, tiny);
  CHECK(tiny[0].value == 42);
}

TEST_CASE("frame lookup: ids, extended vs standard, remote and error frames, pseudo and invalid ids",
          "[codec][lookup]") {
  const Database db = parse_or_fail(
      "BO_ 256 Std: 8 N\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" N\n"
      "BO_ 2147483904 Ext: 8 N\n SG_ B : 0|8@1+ (1,0) [0|0] \"\" N\n"
      "BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 N\n SG_ C : 0|8@1+ (1,0) [0|0] \"\" N\n");
  const Codec codec(db);
  CHECK(codec.messages().size() == 2);  // the pseudo-message is never compiled
  REQUIRE(codec.find(0x100, false) != nullptr);
  CHECK(codec.find(0x100, false)->name() == "Std");
  REQUIRE(codec.find(0x100, true) != nullptr);
  CHECK(codec.find(0x100, true)->name() == "Ext");
  CHECK(codec.find(0x101, false) == nullptr);
  CHECK(codec.find(0x40000000, true) == nullptr);
  CHECK(codec.find(0x1FFFFFFF, true) == nullptr);
  CHECK(codec.find(0xFFFF, false) == nullptr);
  CanFrame f;
  f.id = 0x100;
  CHECK(codec.find(f) == &codec.messages()[0]);
  f.flags = flag_remote;
  CHECK(codec.find(f) == nullptr);
  f.flags = flag_error;
  CHECK(codec.find(f) == nullptr);
  CHECK(codec.find("Ext") == &codec.messages()[1]);
  CHECK(codec.find("Nope") == nullptr);
  const Codec empty;
  CHECK(empty.find(0x100, false) == nullptr);
  CHECK(empty.find(0x100, true) == nullptr);
}

TEST_CASE("every corpus message is found by its frame id", "[codec][lookup]") {
  for (const auto& file : dl::can::test::corpus_files()) {
    INFO(file);
    const Database& db = corpus_db(file);
    const Codec codec(db);
    std::size_t k = 0;
    for (const auto& m : db.messages) {
      if (m.is_pseudo) continue;
      const MessageCodec& mc = codec.messages()[k++];
      const MessageCodec* found = codec.find(m.id, m.extended);
      if (m.invalid_id) {
        CHECK(found != &mc);
        continue;
      }
      REQUIRE(found != nullptr);
      // Duplicate ids resolve to the first definition.
      CHECK(found == codec.find(db.find_message(m.id, m.extended)->name));
    }
  }
}

TEST_CASE("init_frame: id, flags and the length the bus carries", "[codec][encode]") {
  const Codec codec(corpus_db("cantools/variable_dlc.dbc"));
  const MessageCodec* ten = codec.find("TestMessage2");
  REQUIRE(ten != nullptr);
  CanFrame f;
  f.data.fill(0xAA);
  ten->init_frame(f);
  CHECK(f.is_fd());
  CHECK(f.is_extended());
  CHECK(f.len == 12);  // 10 is not an FD length
  CHECK(f.data[11] == 0);
  const MessageCodec* three = codec.find("TestMessage1");
  three->init_frame(f);
  CHECK_FALSE(three->is_fd());
  CHECK(f.len == 3);
}

TEST_CASE("value-table labels and identity signals", "[codec][decode]") {
  const Codec codec(corpus_db("opendbc/tesla_can.dbc"));
  bool found_negative = false;
  for (const auto& m : codec.messages()) {
    for (std::size_t i = 0; i < m.signal_count(); ++i) {
      const std::string* sna = m.label(i, static_cast<std::uint64_t>(std::int64_t{-4096}));
      if (sna != nullptr && *sna == "SNA") found_negative = true;
    }
  }
  CHECK(found_negative);  // SOURCES.md: negative VAL_ keys such as -4096 "SNA"
  const Codec moto(corpus_db("cantools/motohawk.dbc"));
  const MessageCodec* m = moto.find(0x1F0, false);
  const auto enable = static_cast<std::size_t>(m->signal_index("Enable"));
  CHECK(*m->label(enable, 0) == "Disabled");
  CHECK(m->label(enable, 2) == nullptr);
  CHECK(m->is_identity(enable));
  CHECK_FALSE(m->is_identity(static_cast<std::size_t>(m->signal_index("Temperature"))));
}

TEST_CASE("SignalSelection: bound signals land in their slots, other pages are left alone", "[codec][selection]") {
  const Codec codec(corpus_db("cantools/socialledge.dbc"));
  const std::vector<SignalRef> refs{{"SENSOR_SONARS", "SENSOR_SONARS_no_filt_left"},
                                    {"SENSOR_SONARS", "SENSOR_SONARS_left"},
                                    {"SENSOR_SONARS", "SENSOR_SONARS_err_count"}};
  const SignalSelection sel(codec, refs);
  CHECK(sel.size() == 3);
  REQUIRE(sel.frame_ids().size() == 1);
  CHECK(sel.frame_ids()[0] == std::pair<std::uint32_t, bool>{200, false});

  CanFrame f;
  f.id = 200;
  f.len = 8;
  f.timestamp_ns = 123456789;
  const std::vector<std::uint8_t> page0{0x10, 0x00, 0x14, 0xE0, 0x01, 0x28, 0x20, 0x03};  // row 10a
  std::copy(page0.begin(), page0.end(), f.data.begin());
  std::vector<double> values(3, -1.0);
  std::vector<std::int64_t> stamps(3, 0);
  CHECK(sel.decode(f, values, stamps) == 2);
  CHECK(values[0] == -1.0);  // no_filt_left is on page 1
  CHECK(values[1] == Approx(2.0));
  CHECK(values[2] == 1.0);
  CHECK(stamps == std::vector<std::int64_t>{0, 123456789, 123456789});

  f.id = 201;
  CHECK(sel.decode(f, values) == 0);
  f.id = 200;
  f.flags = flag_remote;
  CHECK(sel.decode(f, values) == 0);

  const std::vector<SignalRef> bad_signal{{"SENSOR_SONARS", "nope"}};
  CHECK_THROWS_WITH(SignalSelection(codec, bad_signal), Catch::Contains("no signal 'nope'"));
  const std::vector<SignalRef> bad_message{{"NOPE", "x"}};
  CHECK_THROWS_WITH(SignalSelection(codec, bad_message), Catch::Contains("no message 'NOPE'"));
}

TEST_CASE("64-bit raw values stay exact through decode and encode_raw", "[codec][decode]") {
  const Codec codec(corpus_db("cantools/signed.dbc"));
  const MessageCodec* m = codec.find(0x002, false);  // s64 : 0|64@1-
  REQUIRE(m != nullptr);
  for (const std::int64_t v : {std::numeric_limits<std::int64_t>::min(), std::int64_t{-1}, std::int64_t{0},
                               std::numeric_limits<std::int64_t>::max()}) {
    CanFrame f;
    const std::vector<std::uint64_t> raw{static_cast<std::uint64_t>(v)};
    REQUIRE(m->encode_raw(raw, f).ok());
    std::vector<SignalValue> out(1);
    m->decode(f, out);
    CHECK(out[0].raw_signed() == v);
  }
}

TEST_CASE("a signal beyond 64 bytes is never present and does not block encoding the rest", "[codec][encode]") {
  const Database db =
      parse_or_fail("BO_ 5 M: 8 N\n SG_ Good : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ Far : 600|8@1+ (1,0) [0|0] \"\" N\n");
  const MessageCodec m(db.messages[0]);
  CHECK(m.layout(1).kind == SignalLayout::Kind::outside);
  CanFrame f;
  const std::vector<std::uint64_t> raw{7, 9};
  REQUIRE(m.encode_raw(raw, f).ok());
  CHECK(f.data[0] == 7);
  CHECK(m.set_raw(f, 1, 9).code == EncodeErrc::not_encodable);
  std::vector<SignalValue> out(2);
  m.decode(f, out);
  CHECK(out[0].ok());
  CHECK(out[1].status == SignalStatus::absent);
}

TEST_CASE("decode_signal agrees with decode when a multiplexor up the chain is absent", "[codec][mux]") {
  // Top (byte 2) selects Mid (byte 0) on page 1; Mid selects Leaf (byte 1) on page 5.
  const Database db = parse_or_fail(
      "BO_ 5 M: 3 N\n SG_ Top M : 16|8@1+ (1,0) [0|0] \"\" N\n SG_ Mid m1M : 0|8@1+ (1,0) [0|0] \"\" N\n"
      " SG_ Leaf m5 : 8|8@1+ (1,0) [0|0] \"\" N\nSG_MUL_VAL_ 5 Mid Top 1-1;\nSG_MUL_VAL_ 5 Leaf Mid 5-5;\n");
  const MessageCodec m(db.messages[0]);
  CanFrame f;
  f.len = 2;      // Top is cut off
  f.data[0] = 4;  // Mid does not select Leaf
  std::vector<SignalValue> out(3);
  m.decode(f, out);
  CHECK(out[0].status == SignalStatus::absent);
  CHECK(out[1].status == SignalStatus::absent);
  CHECK(out[2].status == SignalStatus::absent);
  for (std::size_t i = 0; i < 3; ++i) CHECK(m.decode_signal(f, i).status == out[i].status);
  f.len = 3;
  f.data[2] = 1;
  m.decode(f, out);
  CHECK(out[2].status == SignalStatus::inactive);
  CHECK(m.decode_signal(f, 2).status == SignalStatus::inactive);
  f.data[0] = 5;
  CHECK(m.decode_signal(f, 2).ok());
}

TEST_CASE("decimals: the places a signal's factor and offset need, or -1 for no short decimal", "[codec][decimals]") {
  const Database db = parse_or_fail(
      "BO_ 256 Res: 8 N\n"
      " SG_ Tenth : 0|8@1+ (0.1,0) [0|0] \"\" N\n"
      " SG_ Twentieth : 8|8@1+ (0.05,-40) [0|0] \"\" N\n"
      " SG_ Sixteenth : 16|8@1+ (0.0625,0) [0|0] \"\" N\n"
      " SG_ Third : 24|8@1+ (0.333333333333333333,0) [0|0] \"\" N\n"
      " SG_ Count : 32|8@1+ (1,0) [0|0] \"\" N\n"
      " SG_ OffsetOnly : 40|8@1+ (1,-0.25) [0|0] \"\" N\n"
      " SG_ Gps : 48|16@1+ (1e-07,0) [0|0] \"\" N\n"
      "BO_ 257 Flt: 4 N\n"
      " SG_ F : 0|32@1- (0.1,0) [0|0] \"\" N\n"
      "SIG_VALTYPE_ 257 F : 1;\n");
  const Codec codec(db);
  const MessageCodec* m = codec.find("Res");
  REQUIRE(m != nullptr);
  const auto dec = [m](const char* name) { return m->decimals(static_cast<std::size_t>(m->signal_index(name))); };
  CHECK(dec("Tenth") == 1);
  CHECK(dec("Twentieth") == 2);
  CHECK(dec("Sixteenth") == 4);
  CHECK(dec("Third") == -1);
  CHECK(dec("Count") == 0);
  CHECK(dec("OffsetOnly") == 2);
  CHECK(dec("Gps") == 7);
  const MessageCodec* f = codec.find("Flt");
  REQUIRE(f != nullptr);
  CHECK(f->decimals(0) == -1);  // a float's value is not a multiple of the factor
  // Property: every raw value's physical value printed with decimals() places reads back within
  // half a unit of the last place of the value itself (nothing the resolution shows is lost).
  for (const char* name : {"Tenth", "Twentieth", "Sixteenth", "OffsetOnly"}) {
    const auto i = static_cast<std::size_t>(m->signal_index(name));
    const double unit = std::pow(10.0, -m->decimals(i));
    for (std::uint64_t raw = 0; raw < 256; ++raw) {
      const double v = m->to_physical(i, raw);
      const double printed = std::round(v / unit) * unit;
      CHECK(std::abs(printed - v) < 1e-9 * std::max(1.0, std::abs(v)));
    }
  }
}

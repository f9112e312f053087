// test_codec_cases.cpp — every row of dbc-corpus/cantools/decode-cases.md, as a data table:
// the frame decodes to exactly the stated values (and only those signals are present), and
// encoding the values gives back the same bytes.
#include <catch2/catch.hpp>

#include <bit>
#include <cstdint>
#include <string>
#include <vector>

#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "test_dbc_corpus.hpp"

using namespace dl::can;
using dl::can::test::corpus_db;

namespace {

struct Expected {
  const char* signal;
  double physical;
  std::uint64_t raw;
  const char* label = nullptr;  // value-table label, when the case names one
};

struct DecodeCase {
  const char* row;
  const char* file;
  std::uint32_t id;
  bool extended;
  const char* data;              // hex bytes, byte 0 first
  std::vector<Expected> values;  // exactly the signals present in the frame
  bool physical_exact = true;    // false when a value does not fit a double (64-bit raws)
};

constexpr std::uint64_t sraw(std::int64_t v) { return static_cast<std::uint64_t>(v); }
std::uint64_t f32(float v) { return std::bit_cast<std::uint32_t>(v); }
std::uint64_t f64(double v) { return std::bit_cast<std::uint64_t>(v); }

std::vector<std::uint8_t> bytes_of(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i < hex.size();) {
    if (hex[i] == ' ') {
      ++i;
      continue;
    }
    out.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
    i += 2;
  }
  return out;
}

std::string case5_data() {
  std::string hex = "EF CD AB 89 67 45 23 01 EF BE AD DE EF BE AD DE";
  for (int i = 0; i < 48; ++i) hex += " 00";
  return hex;
}

std::vector<DecodeCase> decode_cases() {
  static const std::string c5_data = case5_data();
  return {
      {"1",
       "motohawk.dbc",
       0x1F0,
       false,
       "C0 06 E0 00 00 00 00 00",
       {{"Temperature", 250.55, 55}, {"AverageRadius", 3.2, 32}, {"Enable", 1, 1, "Enabled"}}},
      {"2",
       "motohawk.dbc",
       0x1F0,
       false,
       "01 00 20 00 00 00 00 00",
       {{"Temperature", 229.53, sraw(-2047)}, {"AverageRadius", 0.0, 0}, {"Enable", 0, 0, "Disabled"}}},
      {"3", "foobar.dbc", 0x12331, true, "09 50 00 00 00", {{"Fum", 9, 9}, {"Fam", 5, 5}}},
      {"4", "foobar.dbc", 0x12332, true, "00 00 80 3F", {{"Binary32", 1.0, f32(1.0F)}}},
      {"5",
       "foobar.dbc",
       0x12333,
       true,
       c5_data.c_str(),
       {{"Fie", 81985529216486895.0, 0x0123456789ABCDEFULL}, {"Fas", 16045690984833335023.0, 0xDEADBEEFDEADBEEFULL}},
       false},
      {"6a", "floating_point.dbc", 0x400, false, "75 93 18 04 56 2E 60 C0", {{"Signal1", -129.448, f64(-129.448)}}},
      {"6b",
       "floating_point.dbc",
       0x401,
       false,
       "00 80 01 43 24 B2 96 49",
       {{"Signal1", 129.5, f32(129.5F)}, {"Signal2", 1234500.5, f32(1234500.5F)}}},
      {"7a",
       "signed.dbc",
       0x00A,
       false,
       "B0 B4 4A 55 87 01 81 F7",
       {{"s7", -40, sraw(-40)},
        {"s8big", 90, 90},
        {"s9", 165, 165},
        {"s8", -43, sraw(-43)},
        {"s3big", -4, sraw(-4)},
        {"s3", 1, 1},
        {"s10big", -253, sraw(-253)},
        {"s7big", -9, sraw(-9)}}},
      {"7b s33big", "signed.dbc", 0x004, false, "FF FF FF FD 80 00 00 00", {{"s33big", -5, sraw(-5)}}},
      {"7b s64big", "signed.dbc", 0x003, false, "FF FF FF FF FF FF FF FB", {{"s64big", -5, sraw(-5)}}},
      {"7b s33", "signed.dbc", 0x001, false, "FB FF FF FF 01 00 00 00", {{"s33", -5, sraw(-5)}}},
      {"8a",
       "padding_bit_order.dbc",
       0x001,
       false,
       "82 C9 00 00 02 C9 00 00",
       {{"A", 713, 713}, {"B", 1, 1}, {"C", 713, 713}, {"D", 0, 0}}},
      {"8b",
       "padding_bit_order.dbc",
       0x002,
       false,
       "93 05 00 00 92 05 00 00",
       {{"E", 1, 1}, {"F", 713, 713}, {"G", 0, 0}, {"H", 713, 713}}},
      {"8c", "padding_bit_order.dbc", 0x003, false, "21 03 00 00 00 00 00 00", {{"I", 1, 1}, {"J", 2, 2}, {"K", 3, 3}}},
      {"8d MSG3",
       "padding_bit_order.dbc",
       0x004,
       false,
       "01 23 45 67 89 AB CD EF",
       {{"L", 81985529216486895.0, 0x0123456789ABCDEFULL}},
       false},
      {"8d MSG4",
       "padding_bit_order.dbc",
       0x005,
       false,
       "EF CD AB 89 67 45 23 01",
       {{"M", 81985529216486895.0, 0x0123456789ABCDEFULL}},
       false},
      {"9a",
       "multiplex.dbc",
       0x123456,
       true,
       "20 00 8C 01 00 00 00 00",
       {{"Multiplexor", 8, 8}, {"BIT_C", 1, 1}, {"BIT_G", 1, 1}, {"BIT_J", 1, 1}, {"BIT_L", 1, 1}}},
      {"9b",
       "multiplex.dbc",
       0x123456,
       true,
       "40 00 8C 01 00 00 00 00",
       {{"Multiplexor", 16, 16}, {"BIT_C", 1, 1}, {"BIT_G", 1, 1}, {"BIT_J", 1, 1}, {"BIT_L", 1, 1}}},
      {"9c",
       "multiplex.dbc",
       0x123456,
       true,
       "60 00 8C 35 C3 00 00 00",
       {{"Multiplexor", 24, 24},
        {"BIT_A", 1, 1},
        {"BIT_B", 1, 1},
        {"BIT_C", 1, 1},
        {"BIT_D", 1, 1},
        {"BIT_E", 1, 1},
        {"BIT_F", 1, 1},
        {"BIT_G", 1, 1},
        {"BIT_H", 1, 1},
        {"BIT_J", 1, 1},
        {"BIT_K", 1, 1},
        {"BIT_L", 1, 1}}},
      {"10a",
       "socialledge.dbc",
       0x0C8,
       false,
       "10 00 14 E0 01 28 20 03",
       {{"SENSOR_SONARS_mux", 0, 0},
        {"SENSOR_SONARS_err_count", 1, 1},
        {"SENSOR_SONARS_left", 2.0, 20},
        {"SENSOR_SONARS_middle", 3.0, 30},
        {"SENSOR_SONARS_right", 4.0, 40},
        {"SENSOR_SONARS_rear", 5.0, 50}}},
      {"10b",
       "socialledge.dbc",
       0x0C8,
       false,
       "21 00 1E 80 02 32 C0 03",
       {{"SENSOR_SONARS_mux", 1, 1},
        {"SENSOR_SONARS_err_count", 2, 2},
        {"SENSOR_SONARS_no_filt_left", 3.0, 30},
        {"SENSOR_SONARS_no_filt_middle", 4.0, 40},
        {"SENSOR_SONARS_no_filt_right", 5.0, 50},
        {"SENSOR_SONARS_no_filt_rear", 6.0, 60}}},
      {"11a",
       "multiplex_choices.dbc",
       0x123456,
       true,
       "20 00 8C 01 00 00 00 00",
       {{"Multiplexor", 8, 8, "MULTIPLEXOR_8"},
        {"BIT_C", 1, 1},
        {"BIT_G", 1, 1},
        {"BIT_J", 1, 1},
        {"BIT_L", 1, 1, "On"}}},
      {"11b",
       "multiplex_choices.dbc",
       0x123457,
       true,
       "10 00 00 00 00 00 00 00",
       {{"Multiplexor", 4, 4, "MULTIPLEXOR_4_NO_SIGNALS"}}},
  };
}

}  // namespace

TEST_CASE("decode-cases.md: every row decodes as stated and encodes back to the same bytes", "[codec][cases]") {
  const std::vector<DecodeCase> cases = decode_cases();
  REQUIRE(cases.size() == 23);  // rows 1..11 of the table, the multi-frame rows split
  for (const auto& c : cases) {
    INFO("row " << c.row << " (" << c.file << ")");
    const Database& db = corpus_db(std::string("cantools/") + c.file);
    const Codec codec(db);
    const MessageCodec* m = codec.find(c.id, c.extended);
    REQUIRE(m != nullptr);
    const std::vector<std::uint8_t> data = bytes_of(c.data);
    REQUIRE(data.size() == m->length());

    CanFrame frame;
    frame.id = c.id;
    if (c.extended) frame.flags = flag_extended;
    frame.len = static_cast<std::uint8_t>(data.size());
    std::copy(data.begin(), data.end(), frame.data.begin());
    std::vector<SignalValue> out(m->signal_count());
    m->decode(frame, out);

    std::vector<double> physical(m->signal_count(), 0.0);
    std::vector<std::uint64_t> raw(m->signal_count(), 0);
    std::size_t present = 0;
    for (const auto& v : out) present += v.ok() ? 1U : 0U;
    CHECK(present == c.values.size());
    for (const auto& e : c.values) {
      INFO("signal " << e.signal);
      const std::int32_t i = m->signal_index(e.signal);
      REQUIRE(i >= 0);
      const auto k = static_cast<std::size_t>(i);
      REQUIRE(out[k].status == SignalStatus::ok);
      CHECK(out[k].raw == e.raw);
      CHECK(out[k].value == Approx(e.physical).epsilon(1e-12).margin(1e-12));
      const std::string* label = m->label(k, out[k].raw);
      if (e.label != nullptr) {
        REQUIRE(label != nullptr);
        CHECK(*label == e.label);
      } else {
        CHECK(label == nullptr);
      }
      physical[k] = e.physical;
      raw[k] = e.raw;
    }

    CanFrame encoded;
    const EncodeStatus by_raw = m->encode_raw(raw, encoded);
    INFO(m->describe(by_raw));
    REQUIRE(by_raw.ok());
    CHECK(encoded.len == frame.len);
    CHECK(encoded.id == frame.id);
    CHECK(encoded.is_extended() == c.extended);
    CHECK(std::vector<std::uint8_t>(encoded.data.begin(), encoded.data.begin() + encoded.len) == data);
    if (c.physical_exact) {
      const EncodeStatus by_value = m->encode(physical, encoded);
      INFO(m->describe(by_value));
      REQUIRE(by_value.ok());
      CHECK(std::vector<std::uint8_t>(encoded.data.begin(), encoded.data.begin() + encoded.len) == data);
    }
  }
}

TEST_CASE("decode-cases row 5 is a CAN FD frame", "[codec][cases]") {
  const Codec codec(corpus_db("cantools/foobar.dbc"));
  const MessageCodec* m = codec.find(0x12333, true);
  REQUIRE(m != nullptr);
  CanFrame f;
  m->init_frame(f);
  CHECK(f.is_fd());
  CHECK(f.len == 64);
}

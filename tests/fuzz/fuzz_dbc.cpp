// fuzz_dbc.cpp — libFuzzer target for the DBC parser and the codec built from what it accepts.
// Properties checked beyond "no crash, no sanitizer report":
//   * a failed parse carries exactly one error, with a line and a column;
//   * every message of a parsed file compiles; frames made from the input bytes decode; the raw
//     values decoded from a frame encode again (encode_raw never refuses what decode produced);
//   * the single-signal path (decode_signal) agrees with the full decode, status and raw value.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <vector>

#include "can/codec.hpp"
#include "can/dbc.hpp"

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

void exercise_message(const dl::can::MessageCodec& m, const std::uint8_t* data, std::size_t size) {
  std::vector<dl::can::SignalValue> out(m.signal_count());
  dl::can::CanFrame frame;
  m.init_frame(frame);
  const std::size_t n = std::min<std::size_t>(size, frame.len);
  if (n != 0) std::memcpy(frame.data.data(), data, n);
  m.decode(frame, out);
  std::vector<std::uint64_t> raw(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) raw[i] = out[i].raw;
  dl::can::CanFrame again;
  check(m.encode_raw(raw, again).ok());
  // Decoding is deterministic and the single-signal path agrees with the full one.
  for (std::size_t i = 0; i < out.size(); ++i) {
    const dl::can::SignalValue one = m.decode_signal(frame, i);
    check(one.status == out[i].status && one.raw == out[i].raw);
  }
  // Short frames never read past their length.
  frame.len = static_cast<std::uint8_t>(size % (static_cast<std::size_t>(frame.len) + 1));
  m.decode(frame, out);
  std::vector<double> values(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) values[i] = out[i].value;
  (void)m.encode(values, again);  // may refuse out-of-range values, must not crash
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const dl::can::DbcParseResult result = dl::can::parse_dbc_string(text, "fuzz");
  if (!result.ok()) {
    check(result.error_count() == 1);
    check(result.diagnostics.back().line >= 1 && result.diagnostics.back().column >= 1);
    return 0;
  }
  const dl::can::Codec codec(*result.database);
  std::size_t budget = 256;  // messages exercised per input, so huge inputs stay fast
  for (const auto& m : codec.messages()) {
    if (budget-- == 0) break;
    exercise_message(m, data, size);
    check(codec.find(m.id(), m.extended()) != nullptr || m.id() > dl::can::max_extended_id ||
          (!m.extended() && m.id() > dl::can::max_standard_id));
  }
  return 0;
}

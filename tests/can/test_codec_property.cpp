// test_codec_property.cpp — the compiled codec against a slow, obviously-correct reference, on
// every message of every corpus file:
//   * random raw values → encode → decode gives the same raw values, every multiplexor page
//     included (multiplexor values are walked through every value their signals' ranges name);
//   * every decoded signal (status, raw, physical) equals the bit-by-bit reference decoder, on
//     the encoded frames, on truncated copies of them, and on frames of random bytes; the
//     single-signal path (decode_signal) gives the same status and raw value;
//   * physical values decoded from a raw value convert back to that raw value.
// Seeds are fixed, so a failure reproduces.
#include <catch2/catch.hpp>

#include <algorithm>
#include <bit>
#include <bitset>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "test_dbc_corpus.hpp"

using namespace dl::can;

namespace {

// ---- the reference: the DBC bit numbering spelled out, one bit at a time --------------------
namespace ref {

std::uint64_t mask(std::uint32_t bits) { return bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1; }

// Next bit position of a signal, from its start bit: Intel counts up through bytes LSB-first;
// Motorola goes from the start (MSB) down to bit 0 of a byte, then to bit 7 of the next byte.
std::uint32_t next_position(const Signal& s, std::uint32_t pos) {
  if (s.byte_order == ByteOrder::little_endian) return pos + 1;
  return pos % 8 == 0 ? pos + 15 : pos - 1;
}

struct Value {
  bool present = false;
  std::uint64_t raw = 0;
};

Value extract(const CanFrame& f, std::size_t len, const Signal& s) {
  std::uint64_t raw = 0;
  std::uint32_t pos = s.start_bit;
  for (std::uint32_t i = 0; i < s.length; ++i, pos = next_position(s, pos)) {
    if (pos / 8 >= len) return {};
    const std::uint64_t bit = (static_cast<std::uint64_t>(f.data[pos / 8]) >> (pos % 8)) & 1U;
    if (s.byte_order == ByteOrder::little_endian) {
      raw |= bit << i;  // Intel: the start bit is the LSB
    } else {
      raw = (raw << 1) | bit;  // Motorola: the start bit is the MSB
    }
  }
  const bool negative = s.is_signed && s.value_type == ValueType::integer && ((raw >> (s.length - 1)) & 1U) != 0;
  if (negative) raw |= ~mask(s.length);
  return {true, raw};
}

std::bitset<512> footprint(const Signal& s) {
  std::bitset<512> bits;
  std::uint32_t pos = s.start_bit;
  for (std::uint32_t i = 0; i < s.length && pos < 512; ++i, pos = next_position(s, pos)) bits.set(pos);
  return bits;
}

bool in_ranges(const Signal& s, std::uint64_t mux_value) {
  for (const auto& r : s.mux_ranges) {
    if (mux_value >= r.low && mux_value <= r.high) return true;
  }
  return false;
}

SignalStatus status(const Message& m, const CanFrame& f, std::size_t len, std::size_t i) {
  const Signal& s = m.signals[i];
  if (!extract(f, len, s).present) return SignalStatus::absent;
  if (!s.is_multiplexed) return SignalStatus::ok;
  const auto mux = static_cast<std::size_t>(s.multiplexor);
  const SignalStatus mux_status = status(m, f, len, mux);
  if (mux_status != SignalStatus::ok) return mux_status;
  const std::uint64_t mux_value = extract(f, len, m.signals[mux]).raw & mask(m.signals[mux].length);
  return in_ranges(s, mux_value) ? SignalStatus::ok : SignalStatus::inactive;
}

double physical(const Signal& s, std::uint64_t raw) {
  double x = 0;
  if (s.value_type == ValueType::float32) {
    x = static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(raw)));
  } else if (s.value_type == ValueType::float64) {
    x = std::bit_cast<double>(raw);
  } else {
    x = s.is_signed ? static_cast<double>(static_cast<std::int64_t>(raw)) : static_cast<double>(raw);
  }
  return x * s.factor + s.offset;
}

bool same_double(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return a == b || std::fabs(a - b) <= 1e-12 * std::max(std::fabs(a), std::fabs(b));
}

}  // namespace ref

// ---- the property driver --------------------------------------------------------------------
struct Failures {
  std::vector<std::string> list;
  std::size_t count = 0;
  void add(const std::string& what) {
    if (count++ < 20) list.push_back(what);
  }
};

std::string where(const Message& m, std::size_t i, const char* what) {
  return "message '" + m.name + "' signal '" + m.signals[i].name + "': " + what;
}

// Compares a decode of `f` with the reference; used on every frame the test builds.
void compare_with_reference(const Message& m, const MessageCodec& codec, const CanFrame& f, Failures& fail) {
  std::vector<SignalValue> out(codec.signal_count());
  codec.decode(f, out);
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    const SignalStatus expected = ref::status(m, f, f.len, i);
    const SignalValue one = codec.decode_signal(f, i);
    if (one.status != out[i].status || one.raw != out[i].raw)
      fail.add(where(m, i, "decode_signal differs from decode"));
    if (out[i].status != expected) {
      fail.add(where(m, i, "status differs from the reference") + " (len " + std::to_string(f.len) + ")");
      continue;
    }
    if (expected != SignalStatus::ok) continue;
    const ref::Value v = ref::extract(f, f.len, m.signals[i]);
    if (out[i].raw != v.raw) fail.add(where(m, i, "raw differs from the reference"));
    if (!ref::same_double(out[i].value, ref::physical(m.signals[i], v.raw))) {
      fail.add(where(m, i, "physical value differs from the reference"));
    }
  }
}

std::uint64_t random_raw(const Signal& s, std::mt19937_64& rng) {
  const std::uint64_t mask = ref::mask(s.length);
  std::uint64_t bits = rng() & mask;
  switch (rng() % 8) {
    case 0:
      bits = 0;
      break;
    case 1:
      bits = mask;
      break;  // all ones: max unsigned, -1 signed
    case 2:
      bits = mask >> 1;
      break;  // max signed
    case 3:
      bits = (mask >> 1) + 1;
      break;  // min signed
    default:
      break;
  }
  const bool signed_int = s.is_signed && s.value_type == ValueType::integer;
  if (signed_int && s.length < 64 && ((bits >> (s.length - 1)) & 1U) != 0) bits |= ~mask;
  return bits;
}

std::uint64_t as_raw(const Signal& s, std::uint64_t field) {
  const std::uint64_t mask = ref::mask(s.length);
  field &= mask;
  if (s.is_signed && s.value_type == ValueType::integer && s.length < 64 && ((field >> (s.length - 1)) & 1U) != 0) {
    field |= ~mask;
  }
  return field;
}

struct MuxPlan {
  std::vector<std::size_t> multiplexors;           // in tree order (parents first)
  std::vector<std::vector<std::uint64_t>> values;  // values worth trying for each
  std::size_t combinations = 1;
};

std::size_t depth_of(const Message& m, std::size_t i) {
  std::size_t d = 0;
  for (std::int32_t at = m.signals[i].multiplexor; at != no_signal;
       at = m.signals[static_cast<std::size_t>(at)].multiplexor)
    ++d;
  return d;
}

MuxPlan plan_mux(const Message& m) {
  MuxPlan plan;
  std::vector<std::pair<std::size_t, std::size_t>> order;
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    if (m.signals[i].is_multiplexor) order.emplace_back(depth_of(m, i), i);
  }
  std::sort(order.begin(), order.end());
  for (const auto& [depth, i] : order) {
    std::vector<std::uint64_t> values;
    const std::uint64_t mask = ref::mask(m.signals[i].length);
    for (const auto& s : m.signals) {
      if (!s.is_multiplexed || static_cast<std::size_t>(s.multiplexor) != i) continue;
      for (const auto& r : s.mux_ranges) {
        for (const std::uint64_t v : {r.low, r.high, r.low + (r.high - r.low) / 2}) {
          if (v <= mask) values.push_back(v);
        }
      }
    }
    std::sort(values.begin(), values.end());
    values.erase(std::unique(values.begin(), values.end()), values.end());
    if (values.empty()) values.push_back(0);
    plan.multiplexors.push_back(i);
    plan.combinations = std::min<std::size_t>(plan.combinations * values.size(), 1U << 20U);
    plan.values.push_back(std::move(values));
  }
  return plan;
}

// Which signals the raw values make active (multiplexor values taken from `raw`, not a frame).
std::vector<bool> intended_active(const Message& m, const std::vector<std::uint64_t>& raw) {
  std::vector<bool> active(m.signals.size(), false);
  std::vector<std::pair<std::size_t, std::size_t>> order;
  for (std::size_t i = 0; i < m.signals.size(); ++i) order.emplace_back(depth_of(m, i), i);
  std::sort(order.begin(), order.end());
  for (const auto& [depth, i] : order) {
    const Signal& s = m.signals[i];
    if (!s.is_multiplexed) {
      active[i] = true;
      continue;
    }
    const auto mux = static_cast<std::size_t>(s.multiplexor);
    active[i] = active[mux] && ref::in_ranges(s, raw[mux] & ref::mask(m.signals[mux].length));
  }
  return active;
}

struct Coverage {
  std::vector<bool> seen_ok;
};

// One random frame of message m: encode raw values, decode, compare.
void run_iteration(const Message& m, const MessageCodec& codec, const MuxPlan& plan, std::size_t t,
                   std::mt19937_64& rng, Coverage& coverage, Failures& fail) {
  const std::size_t n = m.signals.size();
  std::vector<std::uint64_t> raw(n);
  for (std::size_t i = 0; i < n; ++i) raw[i] = random_raw(m.signals[i], rng);
  // Walk every combination of multiplexor values first, then pick them at random.
  std::size_t digits = t;
  for (std::size_t k = 0; k < plan.multiplexors.size(); ++k) {
    const auto& values = plan.values[k];
    std::size_t pick = 0;
    if (t < plan.combinations) {
      pick = digits % values.size();
      digits /= values.size();
    } else {
      pick = rng() % (values.size() + 1);  // one extra choice: keep the random value
    }
    if (pick < values.size()) raw[plan.multiplexors[k]] = as_raw(m.signals[plan.multiplexors[k]], values[pick]);
  }
  const std::vector<bool> active = intended_active(m, raw);

  std::vector<std::bitset<512>> prints(n);
  bool overlap = false;
  std::bitset<512> used;
  for (std::size_t i = 0; i < n; ++i) {
    prints[i] = ref::footprint(m.signals[i]);
    if (!active[i]) continue;
    overlap = overlap || (used & prints[i]).any();
    used |= prints[i];
  }

  CanFrame frame;
  std::vector<bool> chosen(n, false);
  if (!overlap) {
    const EncodeStatus st = codec.encode_raw(raw, frame);
    if (!st) fail.add("encode_raw failed: " + codec.describe(st));
    for (std::size_t i = 0; i < n; ++i) chosen[i] = active[i];
  } else {
    // Overlapping signals would overwrite each other: write a non-overlapping subset,
    // multiplexors first so the pages they select stay selected.
    codec.init_frame(frame);
    std::bitset<512> taken;
    std::vector<std::size_t> order = plan.multiplexors;
    for (std::size_t i = 0; i < n; ++i) {
      if (!m.signals[i].is_multiplexor) order.push_back(i);
    }
    for (const std::size_t i : order) {
      if (!active[i] || (taken & prints[i]).any()) continue;
      const EncodeStatus st = codec.set_raw(frame, i, raw[i]);
      if (!st) fail.add("set_raw failed: " + codec.describe(st));
      taken |= prints[i];
      chosen[i] = true;
    }
  }

  std::vector<SignalValue> out(n);
  codec.decode(frame, out);
  for (std::size_t i = 0; i < n; ++i) {
    if (out[i].ok()) coverage.seen_ok[i] = true;
    if (!chosen[i] || ref::status(m, frame, frame.len, i) != SignalStatus::ok) continue;
    if (out[i].raw != raw[i]) {
      std::ostringstream msg;
      msg << where(m, i, "decode(encode(raw)) != raw") << ": wrote " << raw[i] << ", read " << out[i].raw;
      fail.add(msg.str());
    }
    if (!overlap && !out[i].ok()) fail.add(where(m, i, "an encoded active signal does not decode as present"));
  }
  compare_with_reference(m, codec, frame, fail);

  CanFrame truncated = frame;
  truncated.len = static_cast<std::uint8_t>(rng() % (static_cast<std::uint64_t>(frame.len) + 1));
  compare_with_reference(m, codec, truncated, fail);

  CanFrame noise;
  noise.len = static_cast<std::uint8_t>(rng() % 65);
  for (auto& b : noise.data) b = static_cast<std::uint8_t>(rng());
  compare_with_reference(m, codec, noise, fail);
}

// Physical values that double arithmetic can carry back convert to the same raw value.
void check_physical_round_trip(const Message& m, const MessageCodec& codec, const CanFrame& f, Failures& fail) {
  std::vector<SignalValue> out(codec.signal_count());
  codec.decode(f, out);
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    const Signal& s = m.signals[i];
    if (!out[i].ok() || s.value_type != ValueType::integer || s.factor == 0) continue;
    const double back = (out[i].value - s.offset) / s.factor;
    const double exact = s.is_signed ? static_cast<double>(out[i].raw_signed()) : static_cast<double>(out[i].raw);
    if (!(std::fabs(back - exact) < 0.25) || std::fabs(exact) > 9.0e15) continue;  // beyond double precision
    std::uint64_t r = 0;
    const EncodeStatus st = codec.to_raw(i, out[i].value, r);
    if (st.code == EncodeErrc::below_minimum) {
      if (!(out[i].value < s.minimum)) fail.add(where(m, i, "below_minimum for a value inside the range"));
    } else if (st.code == EncodeErrc::above_maximum) {
      if (!(out[i].value > s.maximum)) fail.add(where(m, i, "above_maximum for a value inside the range"));
    } else if (!st) {
      fail.add(where(m, i, "to_raw failed: ") + codec.describe(st));
    } else if (r != out[i].raw) {
      fail.add(where(m, i, "to_raw(physical(raw)) != raw"));
    }
  }
}

}  // namespace

TEST_CASE("codec property: encode/decode round trip and reference agreement on the whole corpus", "[codec][property]") {
  const std::vector<std::string> files = dl::can::test::corpus_files();
  REQUIRE(files.size() >= 53);
  std::size_t messages = 0;
  std::size_t iterations = 0;
  std::size_t pages = 0;
  for (std::size_t file_index = 0; file_index < files.size(); ++file_index) {
    const std::string& file = files[file_index];
    INFO(file);
    const Database& db = dl::can::test::corpus_db(file);
    const Codec codec(db);
    std::mt19937_64 rng(0xDBC0DEULL ^ (file_index * 0x9E3779B97F4A7C15ULL));
    Failures fail;
    std::size_t k = 0;
    for (const auto& m : db.messages) {
      if (m.is_pseudo) continue;
      const MessageCodec& mc = codec.messages()[k++];
      REQUIRE(mc.name() == m.name);
      ++messages;
      const MuxPlan plan = plan_mux(m);
      const std::size_t walk = plan.combinations <= 4096 ? plan.combinations : 0;
      const std::size_t count = std::max<std::size_t>(100, walk + 20);
      Coverage coverage{std::vector<bool>(m.signals.size(), false)};
      for (std::size_t t = 0; t < count; ++t) run_iteration(m, mc, plan, t, rng, coverage, fail);
      for (std::size_t t = 0; t < 20; ++t) {
        std::vector<std::uint64_t> raw(m.signals.size());
        for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = random_raw(m.signals[i], rng);
        CanFrame f;
        if (mc.encode_raw(raw, f)) check_physical_round_trip(m, mc, f, fail);
      }
      iterations += count;
      // Every page the multiplexor values can select was exercised: each multiplexed signal
      // that fits in the frame decoded as present at least once.
      if (walk == 0) continue;
      for (std::size_t i = 0; i < m.signals.size(); ++i) {
        const Signal& s = m.signals[i];
        if (!s.is_multiplexed) continue;
        const Signal& mux = m.signals[static_cast<std::size_t>(s.multiplexor)];
        const bool reachable = s.mux_ranges.front().low <= ref::mask(mux.length) &&
                               mc.layout(i).need_len <= mc.length() &&
                               mc.layout(static_cast<std::size_t>(s.multiplexor)).need_len <= mc.length();
        if (!reachable) continue;
        ++pages;
        if (!coverage.seen_ok[i]) fail.add(where(m, i, "its multiplexor page was never exercised"));
      }
    }
    std::string first_failures;
    for (const auto& f : fail.list) first_failures += f + "\n";
    INFO(fail.count << " failures; the first ones:\n" << first_failures);
    CHECK(fail.count == 0);
  }
  INFO(messages << " messages, " << iterations << " iterations, " << pages << " multiplexed signals exercised");
  CHECK(messages > 2500);  // 2599 in the corpus as of SOURCES.md
  CHECK(pages > 350);      // 370 multiplexed signals are reachable
}

// The daemon's per-frame path: every signal of every corpus message bound to a slot (in a
// shuffled slot order, so the compiled groups are not in signal order), decoded from random
// payloads of random lengths through the compiled fields, against decode_signal per signal.
TEST_CASE("codec property: the compiled SignalSelection equals decode_signal on the whole corpus",
          "[codec][property][selection]") {
  const std::vector<std::string> files = dl::can::test::corpus_files();
  REQUIRE(files.size() >= 53);
  std::size_t frames = 0;
  std::size_t values = 0;
  for (std::size_t file_index = 0; file_index < files.size(); ++file_index) {
    const std::string& file = files[file_index];
    INFO(file);
    const Codec codec(dl::can::test::corpus_db(file));
    std::mt19937_64 rng(0x5E1EC7ULL ^ (file_index * 0x9E3779B97F4A7C15ULL));
    std::vector<SignalRef> refs;
    for (const MessageCodec& m : codec.messages()) {
      if (codec.find(m.name()) != &m) continue;  // a duplicate message name binds to the first
      for (std::size_t i = 0; i < m.signal_count(); ++i) refs.push_back({m.name(), m.signal_name(i)});
    }
    std::shuffle(refs.begin(), refs.end(), rng);
    const SignalSelection sel(codec, refs);
    std::vector<SlotValue> out(sel.max_bound_per_message() + 1);
    std::size_t mismatches = 0;
    for (std::size_t index = 0; index < codec.messages().size(); ++index) {
      const MessageCodec& m = codec.messages()[index];
      const auto mi = static_cast<std::int32_t>(index);
      if (codec.find(m.name()) != &m) continue;
      CHECK(sel.bound_count(mi) == m.signal_count());
      for (int t = 0; t < 20; ++t) {
        CanFrame f;
        m.init_frame(f);
        f.len = static_cast<std::uint8_t>(t % 4 == 0 ? rng() % (f.len + 1U) : f.len);  // some short frames
        for (auto& byte : f.data) byte = static_cast<std::uint8_t>(rng());
        const std::size_t n = sel.decode(mi, f, out);
        std::vector<int> seen(refs.size(), 0);
        for (std::size_t k = 0; k < n; ++k) {
          const SignalRef& r = refs[out[k].slot];
          const SignalValue v = m.decode_signal(f, static_cast<std::size_t>(m.signal_index(r.signal)));
          ++seen[out[k].slot];
          if (r.message != m.name() || !v.ok() ||
              std::bit_cast<std::uint64_t>(v.value) != std::bit_cast<std::uint64_t>(out[k].value))
            ++mismatches;
        }
        std::size_t expected = 0;
        for (std::size_t i = 0; i < m.signal_count(); ++i) expected += m.decode_signal(f, i).ok() ? 1U : 0U;
        if (n != expected) ++mismatches;
        for (const int s : seen) mismatches += s > 1 ? 1U : 0U;
        ++frames;
        values += n;
      }
    }
    CHECK(mismatches == 0);
  }
  INFO(frames << " frames, " << values << " values");
  CHECK(values > 100000);
}

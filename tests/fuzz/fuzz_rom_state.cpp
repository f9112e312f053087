// fuzz_rom_state.cpp — libFuzzer target for the state file parser (rom/rom_state.hpp).
// The first byte chooses the mode: odd, the rest is a body the target seals with its correct
// CRC-32, so the fuzzer reaches the field checks behind the checksum; even, the rest is parsed
// as it is. Properties beyond "no crash, no sanitizer report":
//   * a failure has no entries, a line >= 1 and a message starting "fuzz:<line>: ";
//   * a success holds only persistable entries and the expected fingerprint, and formatting it
//     again parses to the same entries, bit for bit.
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "rom/rom_state.hpp"

namespace {

constexpr std::string_view fingerprint = "fuzz-vehicle";

void check(bool ok) {
  if (!ok) std::abort();
}

std::string sealed(std::string_view body) {
  const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()));
  char line[32];
  std::snprintf(line, sizeof line, "crc32 %08lx\n", crc);
  return std::string(body) + line;
}

bool same(const dl::rom::RomEntry& a, const dl::rom::RomEntry& b) {
  const double xa[] = {a.freq_hz,           a.zeta, a.amplitude, a.lash_deg, a.sigma_deg, a.k_drive_nm_per_deg,
                       a.k_coast_nm_per_deg};
  const double xb[] = {b.freq_hz,           b.zeta, b.amplitude, b.lash_deg, b.sigma_deg, b.k_drive_nm_per_deg,
                       b.k_coast_nm_per_deg};
  return a.kind == b.kind && a.gear == b.gear && a.event == b.event && a.lockup == b.lockup &&
         std::memcmp(xa, xb, sizeof xa) == 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > (1U << 20)) return 0;
  const std::string_view rest(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::string text = (data[0] & 1U) != 0 ? sealed(rest) : std::string(rest);
  const dl::rom::RomStateParse r = dl::rom::parse_rom_state(text, "fuzz", fingerprint);
  if (!r.ok()) {
    check(r.entries.empty() && r.line >= 1);
    check(r.message.rfind("fuzz:" + std::to_string(r.line) + ": ", 0) == 0);
    return 0;
  }
  check(r.message.empty() && r.header.fingerprint == fingerprint);
  for (const auto& e : r.entries) check(dl::rom::persistable(e));
  const dl::rom::RomStateParse again =
      dl::rom::parse_rom_state(dl::rom::format_rom_state(r.header, r.entries), "fuzz", fingerprint);
  check(again.ok() && again.entries.size() == r.entries.size());
  for (std::size_t i = 0; i < r.entries.size(); ++i) check(same(again.entries[i], r.entries[i]));
  return 0;
}

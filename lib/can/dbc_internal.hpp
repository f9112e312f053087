// dbc_internal.hpp — pieces shared by the DBC parser's translation units (not a public API).
#pragma once

#include <bitset>
#include <string>
#include <vector>

#include "can/dbc.hpp"

namespace dl::can::detail {

// Collects diagnostics for one file.
struct DiagnosticSink {
  std::string file;
  std::vector<DbcDiagnostic>* out = nullptr;
  void add(Severity severity, SourcePos pos, std::string message) const {
    out->push_back(DbcDiagnostic{severity, file, pos.line, pos.column, std::move(message)});
  }
  void warn(SourcePos pos, std::string message) const { add(Severity::warning, pos, std::move(message)); }
};

// Bits of a frame (byte * 8 + bit-in-byte, bit 0 = LSB) that a signal covers; signals that
// reach past 64 bytes set `past_end`.
struct SignalFootprint {
  std::bitset<512> bits;
  std::uint32_t end_byte = 0;  // one past the last byte touched
  bool past_end = false;
};
[[nodiscard]] SignalFootprint footprint_of(const Signal& signal);

// After the grammar: resolves multiplexors, long names, frame kinds, and warns about defects.
void resolve_database(Database& db, const DiagnosticSink& sink);

}  // namespace dl::can::detail

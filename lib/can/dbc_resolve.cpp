// dbc_resolve.cpp — what the parser does once the grammar has been read: frame kinds, multiplexor
// references, long names, and the layout checks that turn real-world defects into warnings.
#include <algorithm>
#include <map>
#include <string>
#include <utility>

#include "can/can_frame.hpp"
#include "can/dbc.hpp"
#include "can/dbc_internal.hpp"

namespace dl::can::detail {
namespace {

const std::string* string_attribute(const std::vector<Attribute>& attributes, std::string_view name) {
  for (const auto& a : attributes) {
    if (a.name == name) {
      const auto* text = std::get_if<std::string>(&a.value);
      return text != nullptr && !text->empty() ? text : nullptr;
    }
  }
  return nullptr;
}

// VFrameFormat is an ENUM in CANdb++ files (StandardCAN, ExtendedCAN, ..., StandardCAN_FD,
// ExtendedCAN_FD at indices 14 and 15); some writers give a label string or a bare integer.
bool frame_format_is_fd(const Database& db, const Message& message) {
  const AttributeValue* value = find_attribute(db, message.attributes, "VFrameFormat");
  if (value == nullptr) return false;
  if (const auto* text = std::get_if<std::string>(value)) return text->find("FD") != std::string::npos;
  const auto* index = std::get_if<std::int64_t>(value);
  if (index == nullptr) return false;
  const AttributeDefinition* def = db.find_attribute_definition("VFrameFormat");
  if (def != nullptr && def->type == AttributeType::enumeration) {
    if (*index < 0 || static_cast<std::size_t>(*index) >= def->enum_values.size()) return false;
    return def->enum_values[static_cast<std::size_t>(*index)].find("FD") != std::string::npos;
  }
  return *index == 14 || *index == 15;
}

std::uint32_t cycle_time_ms(const Database& db, const Message& message) {
  const AttributeValue* value = find_attribute(db, message.attributes, "GenMsgCycleTime");
  if (value == nullptr) return 0;
  double ms = 0;
  if (const auto* i = std::get_if<std::int64_t>(value)) ms = static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(value)) ms = *d;
  return ms > 0 && ms < 4.0e9 ? static_cast<std::uint32_t>(ms) : 0;
}

void resolve_frame_kind(const Database& db, Message& m, const DiagnosticSink& sink) {
  m.extended = (m.dbc_id & 0x80000000U) != 0;
  m.id = m.dbc_id & 0x7FFFFFFFU;
  if (m.short_name == independent_signals_message) {
    m.is_pseudo = true;  // holds signals not assigned to any frame; never on the bus
    return;
  }
  if (m.id > max_extended_id) {
    // opendbc uses such ids for records that are not frames (e.g. toyota's diagnostic tables).
    sink.warn(m.pos, "message '" + m.name + "' id " + std::to_string(m.dbc_id) +
                         " does not fit in 29 bits; it cannot be on the bus and is never decoded");
    m.invalid_id = true;
  } else if (!m.extended && m.id > max_standard_id) {
    sink.warn(m.pos,
              "message '" + m.name + "' has standard id " + std::to_string(m.id) + " above 0x7FF; treated as extended");
    m.extended = true;
  }
  m.cycle_time_ms = cycle_time_ms(db, m);
  m.is_fd = frame_format_is_fd(db, m) || m.length > max_classic_len;
  if (m.length > max_fd_len) {
    sink.warn(m.pos, "message '" + m.name + "' length " + std::to_string(m.length) + " exceeds 64 bytes");
  } else if (m.is_fd && !is_valid_fd_len(m.length)) {
    sink.warn(m.pos, "message '" + m.name + "' length " + std::to_string(m.length) +
                         " is not a CAN FD length; its frames carry " +
                         std::to_string(fd_dlc_to_len(len_to_fd_dlc(m.length))) + " bytes");
  }
}

void demote(Signal& s) {
  s.is_multiplexed = false;
  s.multiplexor = no_signal;
  s.mux_ranges.clear();
}

// A plain `mN` signal belongs to the message's top-level `M`; SG_MUL_VAL_ may have named another.
void assign_default_multiplexor(Message& m, const DiagnosticSink& sink) {
  std::vector<std::int32_t> plain;
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    if (m.signals[i].is_multiplexor && !m.signals[i].is_multiplexed) plain.push_back(static_cast<std::int32_t>(i));
  }
  for (auto& s : m.signals) {
    if (!s.is_multiplexed || s.multiplexor != no_signal) continue;
    if (plain.empty()) {
      sink.warn(s.pos, "signal '" + s.name + "' in message '" + m.name +
                           "' is multiplexed but the message has no multiplexor; treated as always present");
      demote(s);
      continue;
    }
    if (plain.size() > 1) {
      sink.warn(s.pos, "signal '" + s.name + "' in message '" + m.name +
                           "' has several candidate multiplexors "
                           "and no SG_MUL_VAL_; using '" +
                           m.signals[static_cast<std::size_t>(plain[0])].name + "'");
    }
    s.multiplexor = plain[0];
  }
}

// A chain of multiplexors that loops can never be resolved: it is broken at the signal that
// closes the loop. Each signal is walked once (0 = not seen, 1 = on this walk, 2 = done).
void break_multiplexor_loops(Message& m, const DiagnosticSink& sink) {
  std::vector<std::uint8_t> state(m.signals.size(), 0);
  std::vector<std::size_t> walk;
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    walk.clear();
    std::int32_t at = static_cast<std::int32_t>(i);
    while (at != no_signal && state[static_cast<std::size_t>(at)] == 0) {
      state[static_cast<std::size_t>(at)] = 1;
      walk.push_back(static_cast<std::size_t>(at));
      at = m.signals[static_cast<std::size_t>(at)].multiplexor;
    }
    if (at != no_signal && state[static_cast<std::size_t>(at)] == 1) {
      Signal& s = m.signals[walk.back()];
      sink.warn(s.pos, "multiplexor chain of signal '" + s.name + "' loops; treated as always present");
      demote(s);
    }
    for (const std::size_t w : walk) state[w] = 2;
  }
}

void resolve_multiplexing(Message& m, const DiagnosticSink& sink) {
  assign_default_multiplexor(m, sink);
  const auto n = static_cast<std::int32_t>(m.signals.size());
  for (std::int32_t i = 0; i < n; ++i) {
    Signal& s = m.signals[static_cast<std::size_t>(i)];
    if (!s.is_multiplexed) continue;
    if (s.multiplexor == i) {
      sink.warn(s.pos, "signal '" + s.name + "' is its own multiplexor; treated as always present");
      demote(s);
      continue;
    }
    Signal& mux = m.signals[static_cast<std::size_t>(s.multiplexor)];
    if (!mux.is_multiplexor) {
      sink.warn(mux.pos,
                "signal '" + mux.name + "' multiplexes '" + s.name + "' but is not marked M; now a multiplexor");
      mux.is_multiplexor = true;
    }
  }
  break_multiplexor_loops(m, sink);
}

bool ranges_intersect(const std::vector<MuxRange>& a, const std::vector<MuxRange>& b) {
  for (const auto& x : a) {
    for (const auto& y : b) {
      if (x.low <= y.high && y.low <= x.high) return true;
    }
  }
  return false;
}

// Two signals can be in the same frame unless some multiplexor on both chains selects them with
// disjoint values.
// Chains deeper than max_depth (no real file comes close) are taken as coexisting.
bool can_coexist(const Message& m, const Signal& a, const Signal& b) {
  constexpr int max_depth = 16;
  int dx = 0;
  for (const Signal* x = &a; x->is_multiplexed && dx < max_depth;
       x = &m.signals[static_cast<std::size_t>(x->multiplexor)], ++dx) {
    int dy = 0;
    for (const Signal* y = &b; y->is_multiplexed && dy < max_depth;
         y = &m.signals[static_cast<std::size_t>(y->multiplexor)], ++dy) {
      if (x->multiplexor == y->multiplexor && !ranges_intersect(x->mux_ranges, y->mux_ranges)) return false;
    }
  }
  return true;
}

void check_overlaps(const Message& m, const std::vector<SignalFootprint>& prints, const DiagnosticSink& sink) {
  constexpr std::size_t max_pair_checks = 200000;  // keeps pathological inputs linear-ish
  std::size_t checks = 0;
  std::size_t overlaps = 0;
  std::pair<std::size_t, std::size_t> first{0, 0};
  for (std::size_t i = 0; i < m.signals.size() && checks < max_pair_checks; ++i) {
    for (std::size_t j = i + 1; j < m.signals.size() && checks < max_pair_checks; ++j, ++checks) {
      if ((prints[i].bits & prints[j].bits).none()) continue;
      if (!can_coexist(m, m.signals[i], m.signals[j])) continue;
      if (overlaps++ == 0) first = {i, j};
    }
  }
  if (overlaps == 0) return;
  sink.warn(m.pos, "message '" + m.name + "': " + std::to_string(overlaps) +
                       " pair(s) of signals overlap without a multiplexor to separate them, first '" +
                       m.signals[first.first].name + "' and '" + m.signals[first.second].name + "'");
}

void check_layout(const Message& m, const DiagnosticSink& sink) {
  if (m.is_pseudo) return;
  if (m.signals.empty()) {
    sink.warn(m.pos, "message '" + m.name + "' has no signals");
    return;
  }
  std::vector<SignalFootprint> prints;
  prints.reserve(m.signals.size());
  for (const auto& s : m.signals) {
    prints.push_back(footprint_of(s));
    const SignalFootprint& p = prints.back();
    if (p.past_end || p.end_byte > m.length) {
      sink.warn(s.pos, "signal '" + s.name + "' reaches byte " + std::to_string(p.end_byte) + ", past the " +
                           std::to_string(m.length) + "-byte length of message '" + m.name +
                           "'; frames of that length leave it absent");
    }
    if (s.factor == 0) sink.warn(s.pos, "signal '" + s.name + "' has factor 0; it cannot be encoded");
  }
  check_overlaps(m, prints, sink);
}

void check_duplicate_ids(const Database& db, const DiagnosticSink& sink) {
  std::map<std::pair<std::uint32_t, bool>, const Message*> seen;
  for (const auto& m : db.messages) {
    if (m.is_pseudo) continue;
    const auto [it, fresh] = seen.emplace(std::make_pair(m.id, m.extended), &m);
    if (!fresh && it->second->dbc_id != m.dbc_id) {
      sink.warn(m.pos, "message '" + m.name + "' has the same frame id as '" + it->second->name + "'");
    }
  }
}

// Bindings, tools and cantools look messages up by name: a second one of a name is unreachable.
void check_duplicate_names(const Database& db, const DiagnosticSink& sink) {
  std::map<std::string_view, const Message*> seen;
  for (const auto& m : db.messages) {
    if (m.is_pseudo) continue;
    const auto [it, fresh] = seen.emplace(m.name, &m);
    if (!fresh) {
      sink.warn(m.pos, "message name '" + m.name + "' is used twice (first at line " +
                           std::to_string(it->second->pos.line) + "); lookups by name find the first");
    }
  }
}

void rename(std::string& name, const std::map<std::string, std::string>& long_names) {
  const auto it = long_names.find(name);
  if (it != long_names.end()) name = it->second;
}

// System*LongSymbol attributes carry the real names of objects whose names CANdb++ cut to 32
// characters. References elsewhere use the short names, so this runs after everything is attached.
void apply_long_names(Database& db) {
  std::map<std::string, std::string> node_names;
  for (auto& node : db.nodes) {
    if (const std::string* full = string_attribute(node.attributes, "SystemNodeLongSymbol")) {
      node_names[node.short_name] = *full;
      node.name = *full;
    }
  }
  for (auto& m : db.messages) {
    if (const std::string* full = string_attribute(m.attributes, "SystemMessageLongSymbol")) m.name = *full;
    rename(m.transmitter, node_names);
    for (auto& tx : m.transmitters) rename(tx, node_names);
    std::map<std::string, std::string> signal_names;
    for (auto& s : m.signals) {
      if (const std::string* full = string_attribute(s.attributes, "SystemSignalLongSymbol")) {
        signal_names[s.short_name] = *full;
        s.name = *full;
      }
      for (auto& r : s.receivers) rename(r, node_names);
    }
    for (auto& group : m.signal_groups) {
      for (auto& name : group.signals) rename(name, signal_names);
    }
  }
  for (auto& ev : db.environment_variables) {
    if (const std::string* full = string_attribute(ev.attributes, "SystemEnvVarLongSymbol")) ev.name = *full;
    for (auto& node : ev.access_nodes) rename(node, node_names);
  }
  for (auto& rel : db.relation_attributes) rename(rel.node, node_names);
}

}  // namespace

SignalFootprint footprint_of(const Signal& s) {
  SignalFootprint p;
  std::uint32_t bit = s.start_bit;
  for (std::uint32_t i = 0; i < s.length; ++i) {
    if (bit >= 512) {
      p.past_end = true;
      break;
    }
    p.bits.set(bit);
    p.end_byte = std::max(p.end_byte, bit / 8 + 1);
    if (s.byte_order == ByteOrder::little_endian) {
      ++bit;
    } else if (bit % 8 == 0) {
      bit += 15;  // Motorola: from a byte's LSB on to the next byte's MSB
    } else {
      --bit;
    }
  }
  return p;
}

void resolve_database(Database& db, const DiagnosticSink& sink) {
  // A DBC without one message decodes nothing: an empty or wrong file, worth saying so.
  if (std::none_of(db.messages.begin(), db.messages.end(), [](const Message& m) { return !m.is_pseudo; }))
    sink.warn(SourcePos{}, "the file defines no messages (BO_): nothing can be decoded with it");
  for (auto& m : db.messages) {
    resolve_frame_kind(db, m, sink);
    resolve_multiplexing(m, sink);
    check_layout(m, sink);
  }
  check_duplicate_ids(db, sink);
  apply_long_names(db);
  check_duplicate_names(db, sink);
}

}  // namespace dl::can::detail

// dbc.cpp — lookups on the DBC model.
#include "can/dbc.hpp"

#include "can/dbc_internal.hpp"

#include <algorithm>

namespace dl::can {

std::string DbcDiagnostic::to_string() const {
  std::string out = file;
  if (line != 0) {
    out += ':' + std::to_string(line);
    if (column != 0) out += ':' + std::to_string(column);
  }
  out += severity == Severity::error ? ": error: " : ": warning: ";
  out += message;
  return out;
}

const std::string* Signal::label_for(std::int64_t raw) const noexcept {
  for (const auto& entry : value_labels) {
    if (entry.value == raw) return &entry.label;
  }
  return nullptr;
}

bool Message::is_multiplexed() const noexcept {
  return std::any_of(signals.begin(), signals.end(), [](const Signal& s) { return s.is_multiplexor; });
}

std::int32_t Message::signal_index(std::string_view wanted) const noexcept {
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].name == wanted) return static_cast<std::int32_t>(i);
  }
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].short_name == wanted) return static_cast<std::int32_t>(i);
  }
  return no_signal;
}

const Signal* Message::find_signal(std::string_view wanted) const noexcept {
  const std::int32_t i = signal_index(wanted);
  return i == no_signal ? nullptr : &signals[static_cast<std::size_t>(i)];
}

const Message* Database::find_message(std::uint32_t wanted_id, bool wanted_extended) const noexcept {
  for (const auto& m : messages) {
    if (!m.is_pseudo && m.id == wanted_id && m.extended == wanted_extended) return &m;
  }
  return nullptr;
}

const Message* Database::find_message(std::string_view wanted) const noexcept {
  for (const auto& m : messages) {
    if (m.name == wanted || m.short_name == wanted) return &m;
  }
  return nullptr;
}

const AttributeDefinition* Database::find_attribute_definition(std::string_view wanted) const noexcept {
  for (const auto& d : attribute_definitions) {
    if (d.name == wanted) return &d;
  }
  return nullptr;
}

std::size_t Database::signal_count() const noexcept {
  std::size_t n = 0;
  for (const auto& m : messages) {
    if (!m.is_pseudo) n += m.signals.size();
  }
  return n;
}

const AttributeValue* find_attribute(const Database& db, const std::vector<Attribute>& on_object,
                                     std::string_view name) noexcept {
  for (const auto& a : on_object) {
    if (a.name == name) return &a.value;
  }
  const AttributeDefinition* def = db.find_attribute_definition(name);
  if (def != nullptr && def->default_value) return &*def->default_value;
  return nullptr;
}

std::size_t DbcParseResult::warning_count() const noexcept {
  return static_cast<std::size_t>(std::count_if(
      diagnostics.begin(), diagnostics.end(), [](const DbcDiagnostic& d) { return d.severity == Severity::warning; }));
}

std::size_t DbcParseResult::error_count() const noexcept {
  return static_cast<std::size_t>(std::count_if(diagnostics.begin(), diagnostics.end(),
                                                [](const DbcDiagnostic& d) { return d.severity == Severity::error; }));
}

std::uint32_t signal_end_byte(const Signal& signal) {
  const detail::SignalFootprint p = detail::footprint_of(signal);
  return p.past_end ? max_signal_end_byte + 1 : p.end_byte;
}

}  // namespace dl::can

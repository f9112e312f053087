#include "config/param_table.hpp"

#include "config/text.hpp"

namespace dl::config {

std::string range_text(const ParamRow& row) {
  std::string s = "[" + format_number(row.min) + ", " + format_number(row.max) + "]";
  if (!row.unit.empty()) s.append(" ").append(row.unit);
  return s;
}

std::string declaration_comment(const ParamRow& row) {
  std::string s;
  if (!row.unit.empty()) s.append(row.unit).append(", ");
  s += "[" + format_number(row.min) + ", " + format_number(row.max) + "] ";
  s.append(row.meaning);
  return s;
}

namespace {

std::string joined(const std::vector<std::string>& problems) {
  std::string s;
  for (const auto& p : problems) {
    if (!s.empty()) s.push_back('\n');
    s.append(p);
  }
  return s;
}

}  // namespace

ConfigError::ConfigError(std::vector<std::string> problems)
    : std::runtime_error(joined(problems)), problems_(std::move(problems)) {}

}  // namespace dl::config

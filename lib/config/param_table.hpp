// param_table.hpp — the row type of every parameter table, and the one configuration error.
//
// Design note. The twin's vehicle parameters (lib/twin/params.cpp) and the analyzer's tunables
// (lib/pipeline/pipeline_config.cpp) are each declared once, in a table whose rows carry the
// same five facts: the YAML key, the unit, the allowed range and a one-line meaning. Each table
// adds what only it needs (accessors, defaults, kinds) around a ParamRow, so the loaders check a
// range and the writers comment a value in one way.
//
// A bad file never loads silently: its loader collects every problem, each written
// "file:line: key: what is wrong", and throws them together as one ConfigError.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace dl::config {

struct ParamRow {
  std::string_view key;   // "detector.pedal_on_pct", "engine.inertia_kgm2"
  std::string_view unit;  // "Hz", "1" for a ratio; empty for a flag or a choice
  double min = 0.0;       // the declared range, inclusive
  double max = 0.0;
  std::string_view meaning;  // one line, copied into written files as a comment

  [[nodiscard]] bool in_range(double value) const noexcept { return value >= min && value <= max; }
};

// "[min, max] unit", the range as problems show it.
[[nodiscard]] std::string range_text(const ParamRow& row);
// "unit, [min, max] meaning", the comment a written file carries after a value.
[[nodiscard]] std::string declaration_comment(const ParamRow& row);

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(std::vector<std::string> problems);
  [[nodiscard]] const std::vector<std::string>& problems() const noexcept { return problems_; }

 private:
  std::vector<std::string> problems_;
};

}  // namespace dl::config

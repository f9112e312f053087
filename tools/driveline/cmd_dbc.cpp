// cmd_dbc.cpp — `driveline dbc check`: parse DBC files and report what they hold.
#include <cstdio>
#include <string>
#include <vector>

#include "args.hpp"
#include "can/dbc.hpp"
#include "commands.hpp"

namespace dl::cli {
namespace {

struct DbcSummary {
  std::size_t messages = 0;
  std::size_t signals = 0;
  std::size_t multiplexed = 0;
  std::size_t fd = 0;
  std::size_t extended = 0;
};

DbcSummary summarize(const can::Database& db) {
  DbcSummary s;
  for (const auto& m : db.messages) {
    if (m.is_pseudo) continue;
    ++s.messages;
    s.signals += m.signals.size();
    s.multiplexed += m.is_multiplexed() ? 1U : 0U;
    s.fd += m.is_fd ? 1U : 0U;
    s.extended += m.extended ? 1U : 0U;
  }
  return s;
}

// Prints the file's summary line and its diagnostics; true if it parsed.
bool check_dbc(const std::string& path, std::size_t max_warnings, bool quiet, bool strict) {
  if (const std::string problem = input_file_problem(path, false); !problem.empty()) {
    std::fprintf(stderr, "%s\n", problem.c_str());
    std::printf("%s: FAILED (%s)\n", path.c_str(), problem.c_str());
    return false;
  }
  const can::DbcParseResult result = can::parse_dbc_file(path);
  std::size_t warnings_shown = 0;
  for (const auto& d : result.diagnostics) {
    const bool is_warning = d.severity == can::Severity::warning;
    if (is_warning && (quiet || warnings_shown++ >= max_warnings)) continue;
    std::fprintf(stderr, "%s\n", d.to_string().c_str());
  }
  const std::size_t warnings = result.warning_count();
  if (!quiet && warnings > max_warnings) {
    std::fprintf(stderr, "%s: ... %zu more warnings not shown\n", path.c_str(), warnings - max_warnings);
  }
  if (!result.ok()) {
    std::printf("%s: FAILED (%zu errors, %zu warnings)\n", path.c_str(), result.error_count(), warnings);
    return false;
  }
  const DbcSummary s = summarize(*result.database);
  std::printf(
      "%s: ok, %zu messages, %zu signals, %zu multiplexed messages, %zu CAN FD, %zu extended ids, "
      "%zu warnings%s\n",
      path.c_str(), s.messages, s.signals, s.multiplexed, s.fd, s.extended, warnings,
      result.database->converted_from_cp1252 ? " (CP1252 text converted to UTF-8)" : "");
  if (strict && warnings > 0) {
    std::fprintf(stderr, "%s: %zu warnings, failing as --strict asks\n", path.c_str(), warnings);
    return false;
  }
  return true;
}

}  // namespace

void register_dbc_commands(CLI::App& app) {
  auto* dbc = app.add_subcommand("dbc", "DBC database tools");
  dbc->require_subcommand(1);
  auto* check = dbc->add_subcommand("check",
                                    "Parse DBC files; print messages, signals, multiplexed messages and "
                                    "warnings per file; exit 1 if any file fails to parse (or, with --strict, warns)");
  static std::vector<std::string> files;
  static std::size_t max_warnings = 20;
  static bool quiet = false;
  static bool strict = false;
  check->add_option("files", files, "DBC files")->required();
  check->add_option("--max-warnings", max_warnings, "warnings to print per file")
      ->check(integer_range(0, 1000000000))
      ->capture_default_str();
  check->add_flag("-q,--quiet", quiet, "print errors and the summary line only");
  check->add_flag("--strict", strict, "exit 1 when a file has any warning");
  check->callback([] {
    bool all_ok = true;
    for (const auto& path : files) all_ok = check_dbc(path, max_warnings, quiet, strict) && all_ok;
    if (!all_ok) throw CLI::RuntimeError(exit_failed);
  });
}

}  // namespace dl::cli

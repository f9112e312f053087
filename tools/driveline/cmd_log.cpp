// cmd_log.cpp — `driveline log check` and `driveline log cat`: read candump -l logs.
#include <cinttypes>
#include <cstdio>
#include <limits>
#include <string>
#include <unordered_set>
#include <vector>

#include "args.hpp"
#include "can/candump.hpp"
#include "commands.hpp"

namespace dl::cli {
namespace {

struct LogSummary {
  std::uint64_t frames = 0;
  std::uint64_t fd_frames = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t backwards = 0;  // timestamps that went back in time
  std::int64_t first_ns = 0;
  std::int64_t last_ns = 0;
};

// Reads one log, printing each malformed line as file:line: message. Returns false on errors and
// on a log without frames (empty, or nothing but bad lines): checking one is never a pass.
bool check_log(const std::string& path, std::size_t max_errors_shown) {
  // A file that cannot be read fails alone: the other files are still checked.
  if (const std::string problem = input_file_problem(path, true); !problem.empty()) {
    std::fprintf(stderr, "%s\n", problem.c_str());
    return false;
  }
  can::CandumpReader reader(path);
  std::size_t shown = 0;
  reader.on_diagnostic([&](const can::LogDiagnostic& d) {
    if (shown++ < max_errors_shown) std::fprintf(stderr, "%s\n", d.to_string().c_str());
  });
  LogSummary s;
  std::unordered_set<std::uint64_t> ids;
  can::CanFrame f;
  std::int64_t prev_ns = std::numeric_limits<std::int64_t>::min();
  while (reader.next(f)) {
    if (s.frames++ == 0) s.first_ns = f.timestamp_ns;
    s.last_ns = f.timestamp_ns;
    if (f.timestamp_ns < prev_ns) ++s.backwards;
    prev_ns = f.timestamp_ns;
    s.fd_frames += f.is_fd() ? 1U : 0U;
    s.error_frames += f.is_error() ? 1U : 0U;
    ids.insert((static_cast<std::uint64_t>(f.flags & (can::flag_extended | can::flag_error)) << 32) | f.id);
  }
  if (shown > max_errors_shown) {
    std::fprintf(stderr, "%s: ... %zu more malformed lines not shown\n", reader.path().c_str(),
                 shown - max_errors_shown);
  }
  const double span_s = static_cast<double>(s.last_ns - s.first_ns) * 1e-9;
  std::printf("%s: %" PRIu64 " lines, %" PRIu64 " frames (%" PRIu64 " FD, %" PRIu64
              " error), %zu ids, %zu interfaces, "
              "%.3f s, %" PRIu64 " timestamps backwards, %" PRIu64 " malformed lines\n",
              reader.path().c_str(), reader.line_number(), s.frames, s.fd_frames, s.error_frames, ids.size(),
              reader.interfaces().size(), span_s, s.backwards, reader.error_count());
  if (s.frames == 0) std::fprintf(stderr, "warning: %s: no frames\n", reader.path().c_str());
  return reader.error_count() == 0 && s.frames != 0;
}

void register_check(CLI::App& log) {
  auto* cmd =
      log.add_subcommand("check", "Read candump -l logs; report frames, ids, time span and every malformed line");
  static std::vector<std::string> files;
  static std::size_t max_shown = 20;
  cmd->add_option("files", files, "candump -l log files ('-' for standard input)")->required();
  cmd->add_option("--max-errors", max_shown, "malformed lines to print per file")
      ->check(integer_range(0, 1000000000))
      ->capture_default_str();
  cmd->callback([] {
    bool all_ok = true;
    for (const auto& path : files) all_ok = check_log(path, max_shown) && all_ok;
    if (!all_ok) throw CLI::RuntimeError(exit_failed);
  });
}

void register_cat(CLI::App& log) {
  auto* cmd =
      log.add_subcommand("cat", "Re-write a candump -l log in canonical form (malformed lines reported, dropped)");
  static std::string in_path;
  static std::string out_path = "-";
  cmd->add_option("input", in_path, "candump -l log ('-' for standard input)")->check(input_file(true))->required();
  cmd->add_option("-o,--out", out_path, "output log ('-' for standard output)")
      ->check(output_file())
      ->capture_default_str();
  cmd->callback([] {
    can::CandumpReader reader(in_path);
    reader.on_diagnostic([](const can::LogDiagnostic& d) { std::fprintf(stderr, "%s\n", d.to_string().c_str()); });
    can::CandumpWriter writer(out_path);
    can::CanFrame f;
    while (reader.next(f)) writer.write(f, reader.interfaces()[f.channel]);
    writer.close();
    if (reader.frame_count() == 0) std::fprintf(stderr, "warning: %s: no frames\n", reader.path().c_str());
    if (reader.error_count() != 0) throw CLI::RuntimeError(exit_failed);
  });
}

}  // namespace

void register_log_commands(CLI::App& app) {
  auto* log = app.add_subcommand("log", "candump -l log files");
  log->require_subcommand(1);
  register_check(*log);
  register_cat(*log);
}

}  // namespace dl::cli

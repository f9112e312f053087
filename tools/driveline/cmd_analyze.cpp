// cmd_analyze.cpp — `driveline analyze`: the daemon's pipeline over a candump log, as fast as the
// CPU allows; a human summary on stdout, the JSON of pipeline_json.hpp in --json, optionally the
// per-window VDV/TWVDV as CSV, and the per-gear averaged H1 FRF over the TI windows (--frf; the
// collector is the report library's, run_observers.hpp, shared with drivelined --report).
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "args.hpp"
#include "can/candump.hpp"
#include "can/codec.hpp"
#include "commands.hpp"
#include "config/gears.hpp"
#include "config/param_table.hpp"
#include "estimate/frf.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/pipeline_config.hpp"
#include "pipeline/pipeline_json.hpp"
#include "pipeline/pipeline_warnings.hpp"
#include "report/run_observers.hpp"
#include "report/run_report.hpp"

namespace dl::cli {
namespace {

struct AnalyzeOptions {
  std::string config_path;
  std::string log_path;
  std::string json_path;
  std::string windows_csv;
  std::string print_config;
  std::string frf_csv;
  std::string report_path;
  std::size_t frf_segment = report::default_frf_segment;
  std::size_t max_errors = 20;
  bool quiet = false;
  bool strict = false;
};

std::string fmt_or_dash(const nlohmann::ordered_json& v, const char* spec) {
  return v.is_number() ? fmt::format(fmt::runtime(spec), v.get<double>()) : std::string("-");
}

void print_events(const nlohmann::ordered_json& events) {
  std::printf("%-3s %9s %4s %9s %8s %6s %-15s %-7s %7s %7s %4s %-12s %6s %6s %7s\n", "typ", "t_s", "gear", "ramp_Nm/s",
              "peak_Nm", "slip", "tcc", "decay", "pp_rpm", "pp_g", "lash", "impact", "f_Hz", "zeta", "vdv");
  for (const auto& e : events) {
    std::printf("%-3s %9.3f %4d %9s %8s %6s %-15s %-7s %7s %7s %4s %-12s %6s %6s %7s\n",
                e["type"].get<std::string>().c_str(), e["t_s"].get<double>(), e["gear"].get<int>(),
                fmt_or_dash(e["ramp_rate_nm_s"], "{:.0f}").c_str(), fmt_or_dash(e["peak_torque_nm"], "{:.0f}").c_str(),
                fmt_or_dash(e["slip_factor"], "{:.1f}").c_str(), e["tcc"].get<std::string>().c_str(),
                e["lockup"].get<std::string>().c_str(), fmt_or_dash(e["pp_tiss_rpm"], "{:.1f}").c_str(),
                fmt_or_dash(e["pp_seat_g"], "{:.3f}").c_str(),
                e["lash_crossings"].is_null() ? "-" : std::to_string(e["lash_crossings"].get<int>()).c_str(),
                e["impact_side"].get<std::string>().c_str(), fmt_or_dash(e["freq_hz"], "{:.3f}").c_str(),
                fmt_or_dash(e["zeta"], "{:.3f}").c_str(), fmt_or_dash(e["vdv"], "{:.3f}").c_str());
  }
}

// A value with its 95 % interval; a withheld (not converged) value shows as "-" with the interval.
std::string with_ci(const nlohmann::ordered_json& v, const nlohmann::ordered_json& ci, const char* f) {
  std::string s = fmt_or_dash(v, f);
  if (ci.is_array()) s += fmt::format(" [{}, {}]", fmt_or_dash(ci[0], f), fmt_or_dash(ci[1], f));
  return s;
}

void print_rom(const nlohmann::ordered_json& rom) {
  std::printf("\n%-4s %-6s | %-34s | %-34s | %-28s | %s\n", "gear", "lockup", "TI f_Hz [95 %] zeta n",
              "TO f_Hz [95 %] zeta n", "lash_deg [95 %] n", "k_drive/k_coast Nm/deg");
  const auto side = [](const nlohmann::ordered_json& s) {
    return fmt::format("{} {} {}", with_ci(s["freq_hz"], s["freq_ci95_hz"], "{:.3f}"), fmt_or_dash(s["zeta"], "{:.3f}"),
                       s["n"].get<std::uint64_t>());
  };
  for (const auto& [gear, g] : rom.items()) {
    const std::string lash =
        fmt::format("{} {}{}", with_ci(g["lash_deg"], g["lash_ci95_deg"], "{:.2f}"), g["lash_n"].get<std::uint64_t>(),
                    g["lash_status"] == "not_converged" ? " (not converged)" : "");
    std::printf("%-4s %-6s | %-34s | %-34s | %-28s | %s / %s\n", gear.c_str(), "locked", side(g["ti"]).c_str(),
                side(g["to"]).c_str(), lash.c_str(), fmt_or_dash(g["k_drive_nm_deg"], "{:.1f}").c_str(),
                fmt_or_dash(g["k_coast_nm_deg"], "{:.1f}").c_str());
    // The open/slipping clutch is its own mode (the engine decoupled): its own row, never pooled.
    if (g["ti_open"]["n"].get<std::uint64_t>() + g["to_open"]["n"].get<std::uint64_t>() > 0)
      std::printf("%-4s %-6s | %-34s | %-34s |\n", gear.c_str(), "open", side(g["ti_open"]).c_str(),
                  side(g["to_open"]).c_str());
  }
}

// One line: the lag estimate (a check of the declared latencies; it changes nothing).
void print_alignment(const pipeline::AlignmentDiagnostics& a) {
  if (!a.enabled) return;
  const estimate::LagSummary& r = a.residual;
  if (!r.ci95_s.valid) {
    std::printf("alignment: %" PRIu64 " usable tip-ins, too few for a residual lag\n", r.used);
    return;
  }
  std::printf(
      "alignment: speeds %+.1f ms relative to prop_torque_nm after the declared latencies (95 %% [%+.1f, "
      "%+.1f] ms, %" PRIu64 " tip-ins; positive: speeds late)\n",
      r.median_s * 1e3, r.ci95_s.lo * 1e3, r.ci95_s.hi * 1e3, r.used);
}

void print_diagnostics(const pipeline::PipelineDiagnostics& d, double seconds) {
  const auto& c = d.detector;
  std::printf("\nframes %" PRIu64 " (unknown ids %" PRIu64 ", decode failures %" PRIu64 ", error %" PRIu64
              "), grid rows %" PRIu64 ", %.3f s CPU-bound wall time (%.0f frames/s)\n",
              d.frames, d.unknown_ids, d.decode_failures, d.error_frames, d.rows, seconds,
              seconds > 0 ? static_cast<double>(d.frames) / seconds : 0.0);
  std::printf("triggers TI %" PRIu64 " TO %" PRIu64 " SB %" PRIu64 "; events %" PRIu64 "; rejected: no gear %" PRIu64
              ", shift %" PRIu64 ", ratio %" PRIu64 ", busy %" PRIu64 ", undecided at the end %" PRIu64
              ", cut short %" PRIu64 "\n",
              c.triggers_ti, c.triggers_to, c.triggers_sb, c.events, c.rejected_no_gear, c.rejected_shift,
              c.rejected_ratio, c.rejected_busy, c.rejected_truncated, c.truncated_events);
  std::uint64_t gaps = 0;
  std::uint64_t stale = 0;
  for (std::size_t i = 0; i < dsp::channel_count; ++i) {
    gaps += d.channel[i].gaps;
    stale += d.channel[i].stale_outputs;
  }
  std::printf("channel gaps %" PRIu64 ", stale grid values %" PRIu64 "; shuffle skipped %" PRIu64
              ", lash skipped %" PRIu64 "; ROM outliers rejected: shuffle %" PRIu64 ", lash %" PRIu64 "\n",
              gaps, stale, d.shuffle_skipped, d.lash_skipped, d.rom_shuffle_rejected, d.rom_lash_rejected);
  print_alignment(d.alignment);
}

bool write_frf(const std::string& path, const report::FrfCollector& c) {
  std::FILE* f = open_output(path);
  if (f == nullptr) return false;
  std::fprintf(f, "gear,f_hz,h1_mag_g_per_nm,h1_phase_deg,coherence,windows,segments\n");
  for (int g = 1; g <= config::max_gears; ++g) {
    const estimate::FrfResult r = c.table.gear(g)->result();
    if (r.segments == 0) continue;
    for (std::size_t k = 0; k < r.freq_hz.size(); ++k) {
      std::fprintf(f, "%d,%.6g,%.6g,%.3f,%.6f,%" PRIu64 ",%" PRIu64 "\n", g, r.freq_hz[k], std::abs(r.h1[k]),
                   std::arg(r.h1[k]) * 180.0 / std::numbers::pi, r.coherence[k], r.windows, r.segments);
    }
  }
  return close_output(f);
}

void print_frf(const report::FrfCollector& c) {
  std::printf("\nFRF seat/prop torque over %" PRIu64 " TI windows (skipped: %" PRIu64 " unclean, %" PRIu64
              " cut short, %" PRIu64 " refused)\n",
              c.ti_windows, c.unclean, c.truncated, c.refused);
  for (int g = 1; g <= config::max_gears; ++g) {
    const estimate::FrfResult r = c.table.gear(g)->result();
    if (r.segments == 0) continue;
    // The shuffle band of the brief (2-10 Hz): where |H1| peaks and how coherent it is there.
    std::size_t peak = 0;
    for (std::size_t k = 0; k < r.freq_hz.size(); ++k) {
      if (r.freq_hz[k] < 2.0 || r.freq_hz[k] > 10.0) continue;
      if (peak == 0 || std::abs(r.h1[k]) > std::abs(r.h1[peak])) peak = k;
    }
    std::printf("gear %d: %" PRIu64 " windows, %" PRIu64
                " segments; |H1| peak in 2-10 Hz at %.2f Hz: %.3g g/Nm, coherence %.2f\n",
                g, r.windows, r.segments, r.freq_hz[peak], std::abs(r.h1[peak]), r.coherence[peak]);
  }
}

// The warnings channel of one run: each warning to stderr as `warning: FILE[:LINE]: text` (after
// max_shown of them only counted) and all of them, up to max_kept, into diagnostics.warnings.
class WarningLog {
 public:
  WarningLog(std::string file, std::size_t max_shown) : file_(std::move(file)), max_shown_(max_shown) {}
  void add(pipeline::Warning w, std::uint64_t line) {
    ++count_;
    const std::string where = line > 0 ? fmt::format("{}:{}", file_, line) : file_;
    if (count_ <= max_shown_) std::fprintf(stderr, "warning: %s: %s\n", where.c_str(), w.text.c_str());
    if (json_.size() >= max_kept) return;
    nlohmann::ordered_json j = {{"kind", pipeline::to_string(w.kind)}, {"file", file_}};
    j["line"] = line > 0 ? nlohmann::ordered_json(line) : nlohmann::ordered_json(nullptr);
    j["message"] = w.text;
    json_.push_back(std::move(j));
  }
  void print_suppressed() const {
    if (count_ > max_shown_)
      std::fprintf(stderr, "warning: %s: %zu warnings in all, %zu not shown (--max-errors)\n", file_.c_str(), count_,
                   count_ - max_shown_);
  }
  [[nodiscard]] std::size_t count() const noexcept { return count_; }
  [[nodiscard]] nlohmann::ordered_json json() const {
    nlohmann::ordered_json j = json_;
    if (count_ > json_.size())
      j.push_back({{"kind", "suppressed"},
                   {"file", file_},
                   {"line", nullptr},
                   {"message", fmt::format("{} more warnings not listed", count_ - json_.size())}});
    return j;
  }

 private:
  static constexpr std::size_t max_kept = 1000;
  std::string file_;
  std::size_t max_shown_;
  std::size_t count_ = 0;
  nlohmann::ordered_json json_ = nlohmann::ordered_json::array();
};

int run_analyze(const AnalyzeOptions& opt) {
  pipeline::AnalyzerConfig config;
  try {
    config = pipeline::load_analyzer_config(opt.config_path);
  } catch (const config::ConfigError& e) {
    for (const auto& p : e.problems()) std::fprintf(stderr, "%s\n", p.c_str());
    return exit_usage;
  }
  for (const auto& n : config.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
  if (!opt.print_config.empty()) {
    if (!write_output(opt.print_config, pipeline::analyzer_config_yaml(
                                            config, "# driveline analyze configuration (written by --print-config)"))) {
      std::fprintf(stderr, "%s: cannot write\n", opt.print_config.c_str());
      return exit_usage;
    }
  }
  const can::Codec codec(config.dbc);
  std::unique_ptr<pipeline::Pipeline> pipeline;
  try {
    pipeline = std::make_unique<pipeline::Pipeline>(codec, config.pipeline);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", opt.config_path.c_str(), e.what());
    return exit_usage;
  }
  report::FrfCollector frf;
  report::RunObservers observers;
  std::unique_ptr<report::RunRecorder> recorder;
  if (!opt.report_path.empty()) {
    recorder = std::make_unique<report::RunRecorder>(*pipeline);
    observers.report = recorder.get();
  }
  if (!opt.frf_csv.empty() || recorder) {  // the report has the FRF too
    std::string_view error;
    if (!report::configure_frf(frf, pipeline->config().detector.sample_rate_hz, opt.frf_segment, &error)) {
      std::fprintf(stderr, "--frf-segment %zu: %.*s\n", opt.frf_segment, static_cast<int>(error.size()), error.data());
      return exit_usage;
    }
    observers.frf = &frf;
  }
  report::attach(*pipeline, observers);
  can::CandumpReader reader(opt.log_path);
  std::size_t shown = 0;
  reader.on_diagnostic([&](const can::LogDiagnostic& d) {
    if (shown++ < opt.max_errors) std::fprintf(stderr, "%s\n", d.to_string().c_str());
  });
  std::FILE* csv = nullptr;
  if (!opt.windows_csv.empty()) {
    csv = open_output(opt.windows_csv);
    if (csv == nullptr) {
      std::fprintf(stderr, "%s: cannot write\n", opt.windows_csv.c_str());
      return exit_usage;
    }
    std::fprintf(csv, "t_start_s,t_end_s,accel,vdv_accel,vdv_torque,twvdv_product,twvdv_geometric,valid\n");
  }
  std::vector<pipeline::EventResult> events;
  pipeline::EventResult r;
  pipeline::VdvWindowResult w;
  const auto drain = [&] {
    while (pipeline->pop_event(r)) events.push_back(r);
    while (pipeline->pop_window(w)) {
      if (recorder) recorder->add_window(w);
      if (csv == nullptr) continue;
      const auto origin = pipeline->first_frame_ns();
      std::fprintf(csv, "%.4f,%.4f,%s,%.6g,%.6g,%.6g,%.6g,%d\n", static_cast<double>(w.t_start_ns - origin) * 1e-9,
                   static_cast<double>(w.t_end_ns - origin) * 1e-9, w.seat ? "seat" : "tossd", w.window.vdv_accel,
                   w.window.vdv_torque, w.window.twvdv_product, w.window.twvdv_geometric, w.window.valid ? 1 : 0);
    }
  };
  WarningLog warnings(reader.path(), opt.max_errors);
  for (auto& f : pipeline::fallback_warnings(*pipeline)) warnings.add(std::move(f), 0);
  // A notice names a frame by its push ordinal; the frames pushed are the log's lines in order,
  // and a notice concerns the current frame or the one held back before it.
  std::uint64_t pushed = 0;
  std::uint64_t lines[2] = {0, 0};
  std::map<std::uint64_t, std::uint64_t> problem_lines;  // first bad frame of a message -> line
  pipeline::FrameNotice notice;
  const auto take_notices = [&] {
    while (pipeline->pop_notice(notice)) {
      const std::uint64_t line = notice.frame == pushed ? lines[1] : lines[0];
      if (notice.kind == pipeline::NoticeKind::time_glitch || notice.kind == pipeline::NoticeKind::time_jump) {
        warnings.add({pipeline::warning_kind(notice.kind), notice.frame, pipeline::describe(notice, codec)}, line);
      } else {
        problem_lines[notice.frame] = line;  // told once, with its count, at the end
      }
    }
  };
  const auto start = std::chrono::steady_clock::now();
  can::CanFrame frame;
  while (reader.next(frame)) {
    lines[0] = lines[1];
    lines[1] = reader.line_number();
    ++pushed;
    pipeline->push(frame);
    take_notices();
    drain();
  }
  pipeline->finish();
  take_notices();
  drain();
  if (reader.frame_count() == 0) warnings.add({pipeline::WarningKind::log, 0, "no frames"}, 0);
  for (auto& run : pipeline::run_warnings(*pipeline)) {
    const auto it = problem_lines.find(run.frame);
    warnings.add(std::move(run), it == problem_lines.end() ? 0 : it->second);
  }
  warnings.print_suppressed();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (csv != nullptr && !close_output(csv)) {
    std::fprintf(stderr, "%s: cannot write\n", opt.windows_csv.c_str());
    return exit_usage;
  }

  nlohmann::ordered_json out;
  out["events"] = nlohmann::ordered_json::array();
  for (const auto& e : events) out["events"].push_back(pipeline::event_json(e, pipeline->first_frame_ns()));
  out["rom"] = pipeline::rom_json(pipeline->rom());
  out["diagnostics"] = pipeline::diagnostics_json(pipeline->diagnostics());
  out["diagnostics"]["log"] = {
      {"file", reader.path()}, {"lines", reader.line_number()}, {"malformed_lines", reader.error_count()}};
  out["diagnostics"]["warnings"] = warnings.json();
  if (!opt.json_path.empty()) {
    if (!write_output(opt.json_path, out.dump(2) + "\n")) {
      std::fprintf(stderr, "%s: cannot write\n", opt.json_path.c_str());
      return exit_usage;
    }
  }
  if (!opt.frf_csv.empty() && !write_frf(opt.frf_csv, frf)) {
    std::fprintf(stderr, "%s: cannot write\n", opt.frf_csv.c_str());
    return exit_usage;
  }
  if (recorder) {
    const report::RunSource source{opt.config_path,      config.dbc_path,      reader.path(),
                                   reader.line_number(), reader.error_count(), seconds};
    const nlohmann::ordered_json data = report::run_report_data(*recorder, frf, out, source);
    if (!write_output(opt.report_path, report::render_run_report(data))) {
      std::fprintf(stderr, "%s: cannot write\n", opt.report_path.c_str());
      return exit_usage;
    }
  }
  if (!opt.quiet) {
    print_events(out["events"]);
    print_rom(out["rom"]);
    if (!opt.frf_csv.empty()) print_frf(frf);
    print_diagnostics(pipeline->diagnostics(), seconds);
  }
  if (shown > opt.max_errors)
    std::fprintf(stderr, "%s: ... %zu more malformed lines not shown\n", reader.path().c_str(), shown - opt.max_errors);
  if (reader.error_count() != 0) return exit_failed;
  if (opt.strict && warnings.count() > 0) {
    std::fprintf(stderr, "%s: %zu warnings, failing as --strict asks\n", reader.path().c_str(), warnings.count());
    return exit_failed;
  }
  return exit_ok;
}

}  // namespace

void register_analyze_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "analyze", "Run the analysis pipeline over a candump log: events, shuffle, lash, VDV, ROM per gear");
  static AnalyzeOptions opt;
  cmd->add_option("--config", opt.config_path, "analyzer YAML (DBC, vehicle file, channel map, tunables)")
      ->check(input_file(false))
      ->required();
  cmd->add_option("--log", opt.log_path, "candump -l log ('-' for standard input)")
      ->check(input_file(true))
      ->required();
  cmd->add_option("--json", opt.json_path, "write the results as JSON here ('-' for standard output)")
      ->check(output_file());
  cmd->add_option("--windows-csv", opt.windows_csv,
                  "write every VDV/TWVDV window as CSV here ('-' for standard output)")
      ->check(output_file());
  cmd->add_option("--frf", opt.frf_csv,
                  "write per gear the averaged H1 FRF (seat accel g / prop torque Nm) and coherence over the TI "
                  "windows as CSV here ('-' for standard output)")
      ->check(output_file());
  cmd->add_option("--report", opt.report_path,
                  "write the run report here: one self-contained HTML file (summary, timeline, per-event fits, "
                  "per-gear plots) that opens from disk with no network")
      ->check(output_file());
  cmd->add_option("--frf-segment", opt.frf_segment, "FRF Welch segment length in grid samples (half overlap, Hann)")
      ->check(integer_range(2, 1 << 20))
      ->capture_default_str();
  cmd->add_option("--print-config", opt.print_config,
                  "write the complete configuration (every tunable) as YAML here ('-' for standard output)")
      ->check(output_file());
  cmd->add_option("--max-errors", opt.max_errors, "malformed log lines, and warnings, to print")
      ->check(integer_range(0, 1000000000))
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", opt.quiet, "no summary on standard output");
  cmd->add_flag("--strict", opt.strict, "exit 1 when there is any warning (CI, acceptance runs)");
  cmd->callback([] {
    const int rc = run_analyze(opt);
    if (rc != exit_ok) throw CLI::RuntimeError(rc);
  });
}

}  // namespace dl::cli

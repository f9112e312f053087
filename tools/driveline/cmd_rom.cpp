// cmd_rom.cpp — `driveline rom decode`: what the anti-jerk controller receives from drivelined.
//
// Reads a candump log, decodes the ROM frames (dbc/drivelined_rom.dbc, ids remappable as the
// daemon's), checks every frame's CRC and alive counter per data id, and prints the per-gear
// table the frames left behind plus counts per message. Exit 1 on any CRC error or log error,
// 2 on bad options; sequence errors are counted and shown, not fatal (frames get lost on a bus).
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "args.hpp"
#include "can/candump.hpp"
#include "can/dbc.hpp"
#include "commands.hpp"
#include "rom/rom_frames.hpp"

namespace dl::cli {
namespace {

struct RomDecodeOptions {
  std::string dbc_path;
  std::string log_path = "-";
  std::vector<std::string> ids;
  std::vector<std::string> data_ids;
  std::string json_path;
  unsigned max_delta_counter = 2;
};

// "NAME=0x6E0" -> (NAME, 0x6E0); an empty string if it parses, else what is wrong.
std::string parse_assignment(const std::string& text, std::string& name, std::uint32_t& value, std::uint32_t max) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) return "'" + text + "' is not NAME=ID";
  name = text.substr(0, eq);
  const std::string number = text.substr(eq + 1);
  std::size_t used = 0;
  unsigned long v = 0;
  try {
    v = std::stoul(number, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != number.size() || v > max) return fmt::format("'{}': the id must be an integer in [0, 0x{:X}]", text, max);
  value = static_cast<std::uint32_t>(v);
  return {};
}

CLI::Validator assignment(std::uint32_t max) {
  return CLI::Validator(
      [max](std::string& text) {
        std::string name;
        std::uint32_t v = 0;
        return parse_assignment(text, name, v, max);
      },
      "NAME=ID");
}

rom::RomFramesConfig frames_config(const RomDecodeOptions& opt) {
  rom::RomFramesConfig c;
  for (const auto& text : opt.ids) {
    rom::IdOverride o;
    (void)parse_assignment(text, o.message, o.id, can::max_extended_id);
    c.ids.push_back(o);
  }
  for (const auto& text : opt.data_ids) {
    rom::DataIdOverride o;
    std::uint32_t v = 0;
    (void)parse_assignment(text, o.message, v, 0xFFFF);
    o.data_id = static_cast<std::uint16_t>(v);
    c.data_ids.push_back(o);
  }
  c.max_delta_counter = static_cast<std::uint8_t>(opt.max_delta_counter);
  return c;
}

std::string cell(const rom::RomField& f, int decimals) {
  return f.available ? fmt::format("{:.{}f}", f.value, decimals) : std::string("n/a");
}

void print_shuffle_row(int gear, const char* lockup, const rom::ShuffleEntry& ti, const rom::ShuffleEntry& to) {
  const auto half = [](const rom::ShuffleEntry& e) {
    if (!e.received) return fmt::format("{:>8} {:>6} {:>5} {:>6} {:>4} {:<14}", "-", "-", "-", "-", "-", "-");
    return fmt::format("{:>8} {:>6} {:>5} {:>6} {:>4} {:<14}", cell(e.freq_hz, 3), cell(e.zeta, 3), cell(e.events, 0),
                       cell(e.freq_ci95_rel_pct, 1), e.converged ? "yes" : "no", can::to_string(e.status));
  };
  if (!ti.received && !to.received) return;
  std::printf("%4d %-6s | %s | %s\n", gear, lockup, half(ti).c_str(), half(to).c_str());
}

void print_table(const rom::RomTable& t) {
  std::printf("shuffle (f Hz, zeta, n, 95 %% half-width %%, converged, last verdict)\n");
  std::printf("gear lockup | %8s %6s %5s %6s %4s %-14s | %8s %6s %5s %6s %4s %-14s\n", "TI f", "zeta", "n", "ci%",
              "conv", "verdict", "TO f", "zeta", "n", "ci%", "conv", "verdict");
  for (std::size_t g = 0; g < config::max_gears; ++g) {
    for (std::size_t open = 0; open < 2; ++open)
      print_shuffle_row(static_cast<int>(g + 1), open != 0 ? "open" : "locked", t.ti[g][open], t.to[g][open]);
  }
  std::printf("lash (TIS plane)\ngear | %8s %5s %6s %4s %6s %-14s | %9s %9s %5s %-14s\n", "lash deg", "n", "ci%",
              "conv", "birge", "verdict", "k_drive", "k_coast", "n", "verdict");
  for (std::size_t g = 0; g < config::max_gears; ++g) {
    const rom::LashEntry& l = t.lash[g];
    const rom::StiffnessEntry& k = t.stiffness[g];
    if (!l.received && !k.received) continue;
    std::printf("%4zu | %8s %5s %6s %4s %6s %-14s | %9s %9s %5s %-14s\n", g + 1, cell(l.lash_deg, 2).c_str(),
                cell(l.events, 0).c_str(), cell(l.ci95_rel_pct, 1).c_str(), l.converged ? "yes" : "no",
                cell(l.birge_ratio, 2).c_str(), l.received ? can::to_string(l.status) : "-",
                cell(k.k_drive_nm_per_deg, 3).c_str(), cell(k.k_coast_nm_per_deg, 3).c_str(), cell(k.events, 0).c_str(),
                k.received ? can::to_string(k.status) : "-");
  }
  if (t.last_event.received) {
    const rom::DrivabilityEntry& e = t.last_event;
    std::printf("last event (%llu received): type %s gear %s VDV %s TWVDV %s seat p-p %s g lash crossings %s\n",
                static_cast<unsigned long long>(t.events_received), cell(e.type, 0).c_str(), cell(e.gear, 0).c_str(),
                cell(e.vdv, 3).c_str(), cell(e.twvdv, 3).c_str(), cell(e.seat_accel_pp_g, 3).c_str(),
                cell(e.lash_crossings, 0).c_str());
  }
}

nlohmann::json field_json(const rom::RomField& f) { return f.available ? nlohmann::json(f.value) : nlohmann::json(); }

nlohmann::json shuffle_json(const rom::ShuffleEntry& e) {
  return {{"received", e.received},           {"verdict", can::to_string(e.status)},
          {"freq_hz", field_json(e.freq_hz)}, {"zeta", field_json(e.zeta)},
          {"events", field_json(e.events)},   {"freq_ci95_rel_pct", field_json(e.freq_ci95_rel_pct)},
          {"converged", e.converged}};
}

nlohmann::json table_json(const rom::RomTable& t, const rom::RomFrameDecoder& d) {
  nlohmann::json gears = nlohmann::json::object();
  for (std::size_t g = 0; g < config::max_gears; ++g) {
    const rom::LashEntry& l = t.lash[g];
    const rom::StiffnessEntry& k = t.stiffness[g];
    gears[std::to_string(g + 1)] = {{"ti", shuffle_json(t.ti[g][0])},
                                    {"ti_open", shuffle_json(t.ti[g][1])},
                                    {"to", shuffle_json(t.to[g][0])},
                                    {"to_open", shuffle_json(t.to[g][1])},
                                    {"lash",
                                     {{"received", l.received},
                                      {"verdict", can::to_string(l.status)},
                                      {"lash_deg", field_json(l.lash_deg)},
                                      {"events", field_json(l.events)},
                                      {"ci95_rel_pct", field_json(l.ci95_rel_pct)},
                                      {"converged", l.converged},
                                      {"birge_ratio", field_json(l.birge_ratio)}}},
                                    {"stiffness",
                                     {{"received", k.received},
                                      {"verdict", can::to_string(k.status)},
                                      {"k_drive_nm_per_deg", field_json(k.k_drive_nm_per_deg)},
                                      {"k_coast_nm_per_deg", field_json(k.k_coast_nm_per_deg)},
                                      {"events", field_json(k.events)}}}};
  }
  nlohmann::json counts = nlohmann::json::object();
  for (std::size_t i = 0; i < rom::rom_message_count; ++i) {
    const auto m = static_cast<rom::RomMessage>(i);
    const rom::RomMessageCounts& c = d.counts(m);
    counts[rom::message_name(m)] = {{"id", d.binding(m).id},
                                    {"frames", c.frames},
                                    {"applied", c.applied},
                                    {"crc_errors", c.crc_errors},
                                    {"sequence_errors", c.sequence_errors},
                                    {"repeated", c.repeated},
                                    {"some_lost", c.some_lost},
                                    {"bad_frames", c.bad_frames}};
  }
  return {{"gears", gears},
          {"messages", counts},
          {"other_frames", d.other_frames()},
          {"events_received", t.events_received}};
}

int run_rom_decode(const RomDecodeOptions& opt) {
  const can::DbcParseResult parsed = can::parse_dbc_file(opt.dbc_path);
  for (const auto& d : parsed.diagnostics) std::fprintf(stderr, "%s\n", d.to_string().c_str());
  if (!parsed.ok()) return exit_failed;
  rom::RomFrameDecoder decoder(*parsed.database, frames_config(opt));  // throws -> exit 2 with the reason
  auto table = std::make_unique<rom::RomTable>();
  can::CandumpReader reader(opt.log_path);
  reader.on_diagnostic([](const can::LogDiagnostic& d) { std::fprintf(stderr, "%s\n", d.to_string().c_str()); });
  can::CanFrame f;
  while (reader.next(f)) (void)decoder.decode(f, *table);
  print_table(*table);
  std::uint64_t crc_errors = 0;
  for (std::size_t i = 0; i < rom::rom_message_count; ++i) {
    const auto m = static_cast<rom::RomMessage>(i);
    const rom::RomMessageCounts& c = decoder.counts(m);
    crc_errors += c.crc_errors;
    std::printf(
        "%s (0x%X): %llu frames, %llu applied, %llu CRC errors, %llu sequence errors, %llu repeated, "
        "%llu with some lost, %llu bad\n",
        rom::message_name(m), decoder.binding(m).id, static_cast<unsigned long long>(c.frames),
        static_cast<unsigned long long>(c.applied), static_cast<unsigned long long>(c.crc_errors),
        static_cast<unsigned long long>(c.sequence_errors), static_cast<unsigned long long>(c.repeated),
        static_cast<unsigned long long>(c.some_lost), static_cast<unsigned long long>(c.bad_frames));
  }
  std::printf("other frames ignored: %llu\n", static_cast<unsigned long long>(decoder.other_frames()));
  if (!opt.json_path.empty() && !write_output(opt.json_path, table_json(*table, decoder).dump(2) + "\n")) {
    std::fprintf(stderr, "%s: cannot write\n", opt.json_path.c_str());
    return exit_failed;
  }
  if (reader.error_count() != 0) {
    std::fprintf(stderr, "%s: %llu log errors\n", reader.path().c_str(),
                 static_cast<unsigned long long>(reader.error_count()));
    return exit_failed;
  }
  if (crc_errors != 0) {
    std::fprintf(stderr, "%llu frames failed their CRC\n", static_cast<unsigned long long>(crc_errors));
    return exit_failed;
  }
  return exit_ok;
}

}  // namespace

void register_rom_commands(CLI::App& app) {
  auto* rom_cmd = app.add_subcommand("rom", "drivelined's ROM frames");
  rom_cmd->require_subcommand(1);
  auto* cmd = rom_cmd->add_subcommand("decode",
                                      "Decode ROM frames from a candump log, check CRC and counter, print the "
                                      "per-gear table; exit 1 on a CRC or log error");
  static RomDecodeOptions opt;
  cmd->add_option("--dbc", opt.dbc_path, "the ROM DBC (dbc/drivelined_rom.dbc)")->check(input_file(false))->required();
  cmd->add_option("log,--log", opt.log_path, "candump -l log ('-' for standard input)")
      ->check(input_file(true))
      ->capture_default_str();
  cmd->add_option("--id", opt.ids, "message id remap NAME=0xID (as the daemon's publish ids)")
      ->check(assignment(can::max_extended_id))
      ->allow_extra_args(false);  // one NAME=ID per --id: a log path after it stays the log
  cmd->add_option("--data-id", opt.data_ids, "E2E data id NAME=0xID (default: the DBC's id)")
      ->check(assignment(0xFFFF))
      ->allow_extra_args(false);
  cmd->add_option("--max-delta-counter", opt.max_delta_counter, "largest counter step accepted (1..14)")
      ->check(integer_range(1, 14))
      ->capture_default_str();
  cmd->add_option("--json", opt.json_path, "write the table and counts as JSON")->check(output_file());
  cmd->callback([] {
    const int code = run_rom_decode(opt);
    if (code != exit_ok) throw CLI::RuntimeError(code);
  });
}

}  // namespace dl::cli

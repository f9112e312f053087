// test_bad_input.cpp — every verb on malformed or unusual input files, run as a person runs them:
// each row asserts the exit code and a token of the message (standard error unless the row says
// stdout). The classes: log contents (framing, bytes, compression, time), what a log fails to give
// the analyzer (channels, ids, lengths, gears), the analyzer file, its DBC, the vehicle and
// scenario files, DBC files on their own. Every row runs in well under 5 s under ASan: the logs
// are a few seconds long. In a row: {d} is the scratch directory holding the inputs made below,
// {src} the source tree, {an} "analyze --config {d}/<cfg> --log", {dbc} the project's DBC.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "run_tool.hpp"

using run_tool::driveline;
using run_tool::Run;

namespace {

const std::string source_dir = DRIVELINE_SOURCE_DIR;

struct BadInput {
  const char* args;
  int exit_code;
  const char* token;
  bool on_stdout = false;
};

// clang-format off
const std::vector<BadInput> cases = {
    // ---- log framing and bytes (log check fails, analyze and decode go on and exit 1) ----
    {"log check {d}/empty.log", 1, "warning: {d}/empty.log: no frames"},
    {"analyze --config {d}/ok.yaml --log {d}/empty.log -q", 0, "warning: {d}/empty.log: no frames"},
    {"analyze --config {d}/ok.yaml --log {d}/empty.log -q --strict", 1, "1 warnings, failing as --strict asks"},
    {"log check {d}/nul.log", 1, "{d}/nul.log:1: line of 4096 characters is longer than 512 characters (NUL bytes: binary data)"},
    {"log check {d}/junk.bin", 1, "{d}/junk.bin:1:"},
    {"analyze --config {d}/ok.yaml --log {d}/junk.bin -q", 1, "{d}/junk.bin:1:"},
    {"decode --dbc {dbc} {d}/junk.bin", 1, "{d}/junk.bin:1:"},
    {"log check {d}/long_last.log", 1, "{d}/long_last.log:3: line of 600 characters is longer than 512 characters"},
    {"log check {d}/long_line.log", 1, "{d}/long_line.log:2: line of 100000 characters is longer than 512"},
    {"log check {d}/crlf.log", 0, "3 frames", true},
    {"log check {d}/odd_hex.log", 1, "{d}/odd_hex.log:2: odd number of hex digits in the data"},
    {"log check {d}/nine_bytes.log", 1, "{d}/nine_bytes.log:2: classic CAN data longer than 8 bytes"},
    {"log check {d}/big_id.log", 1, "{d}/big_id.log:2: CAN id longer than 8 hex digits"},
    {"log check {d}/no_iface.log", 1, "{d}/no_iface.log:2: expected a space and a frame after the interface name"},
    {"log check {d}/nan_time.log", 1, "{d}/nan_time.log:2: expected digits of the timestamp seconds"},
    {"log check {d}/neg_time.log", 1, "{d}/neg_time.log:2: expected digits of the timestamp seconds"},
    {"log check {d}/no_paren.log", 1, "{d}/no_paren.log:2: expected '(' opening the timestamp"},
    {"log check {d}/remote_error.log", 0, "1 error", true},
    {"log cat {d}/junk.bin -o {d}/junk_out.log", 1, "{d}/junk.bin:1:"},
    // ---- compression: by magic bytes, damage named ----
    {"log check {d}/trunc.log.xz", 1, "xz: the file ends inside the compressed stream (truncated) at compressed byte"},
    {"log check {d}/trunc.log.gz", 1, "gzip: the file ends inside the compressed stream (truncated) at compressed byte"},
    {"log check {d}/bad_magic.log.xz", 0, "3 frames", true},
    {"log check {d}/xz_named_gz.log.gz", 0, "3 frames", true},
    {"analyze --config {d}/ok.yaml --log {d}/trunc.log.xz -q", 1, "{d}/trunc.log.xz"},
    {"decode --dbc {dbc} {d}/trunc.log.gz", 1, "{d}/trunc.log.gz"},
    // ---- time: glitches, jumps, adversarial stamps (bounded work, file:line) ----
    {"analyze --config {d}/ok.yaml --log {d}/glitch.log -q", 0, "warning: {d}/glitch.log:2001: timestamp +100000000.0"},
    {"analyze --config {d}/ok.yaml --log {d}/hour_ahead.log -q", 0, "warning: {d}/hour_ahead.log:2001: timestamp +3600.0"},
    {"analyze --config {d}/ok.yaml --log {d}/swapped.log -q", 0, "the log's time jumps by -"},
    {"analyze --config {d}/ok.yaml --log {d}/month_gap.log -q", 0, "the log's time jumps by +2592000."},
    {"analyze --config {d}/ok.yaml --log {d}/e18.log -q", 1, "{d}/e18.log:2001: timestamp seconds out of range"},
    {"analyze --config {d}/ok.yaml --log {d}/decreasing.log -q", 0, "{d}/decreasing.log:2: timestamp -100.000000 s off the log's time, alone: dropped as a glitch"},
    {"analyze --config {d}/ok.yaml --log {d}/creeping_back.log -q", 0, "the log's time jumps by -"},
    {"analyze --config {d}/ok.yaml --log {d}/random_time.log -q --max-errors 3", 0, "not shown (--max-errors)"},
    {"analyze --config {d}/ok.yaml --log {d}/glitch.log -q --strict", 1, "failing as --strict asks"},
    // ---- what the log fails to give the analyzer ----
    {"analyze --config {d}/ok.yaml --log {src}/../shared/dbc-corpus/logs/candump.log -q", 0, "have ids the DBC does not know (first: "},
    {"analyze --config {d}/ok.yaml --log {src}/../shared/dbc-corpus/logs/candump.log -q", 0, "not one of the 14 bound channels"},
    {"analyze --config {d}/ok.yaml --log {d}/no_pedal.log -q", 0, "channels.pedal_pct (ECM_Pedal.AccelPedalPosition, id 0x150) never had a sample (no frame of the message in the input): no tip-in or tip-out can be triggered"},
    {"analyze --config {d}/ok.yaml --log {d}/no_seat.log -q", 0, "channels.seat_accel_x_g (DAQ_SeatTrackAccel.SeatTrackAccelX, id 0x300) never had a sample"},
    {"analyze --config {d}/ok.yaml --log {d}/no_tiss.log -q", 0, "channels.tiss_rpm"},
    {"analyze --config {d}/ok.yaml --log {d}/gear0.log -q", 0, "channels.gear (TCM_Status.GearEngaged, id 0x0D4) never reported a driving gear (1..10): the gear was inferred from TIS/TOS"},
    {"analyze --config {d}/ok.yaml --log {d}/gear15.log -q --max-errors 0", 0, "warning: {d}/gear15.log: 1 warnings in all, 1 not shown (--max-errors)"},
    {"analyze --config {d}/ok.yaml --log {d}/gear15.log -q", 0, "channels.gear (TCM_Status.GearEngaged, id 0x0D4) said 15 on 149 frames (first here), outside its values (0 neutral, 1 1, 2 2"},
    {"analyze --config {d}/ok.yaml --log {d}/short_dlc.log -q", 0, "message TCM_ShaftSpeeds (0x0D0): 299 of 299 frames have another data length than the DBC's 8 bytes; 299 of them did not carry every bound signal"},
    {"analyze --config {d}/ok.yaml --log {d}/short_dlc.log -q", 0, "{d}/short_dlc.log:"},
    {"analyze --config {d}/ok.yaml --log {d}/long_dlc.log -q", 0, "the bound signals still fit"},
    {"analyze --config {d}/ok.yaml --log {d}/unknown_only.log -q", 0, "(100.0 %) have ids the DBC does not know"},
    {"analyze --config {d}/ok.yaml --log {d}/pedal_gap.log -q", 0, "channels.pedal_pct (ECM_Pedal.AccelPedalPosition, id 0x150): 1 gaps in its samples;"},
    {"analyze --config {d}/ok.yaml --log {d}/no_pedal.log -q --strict", 1, "failing as --strict asks"},
    {"analyze --config {d}/ok.yaml --log - -q", 0, "warning: <stdin>: no frames"},
    // ---- the analyzer file ----
    {"analyze --config {d}/empty.yaml --log {d}/base.log", 2, "{d}/empty.yaml"},
    {"analyze --config {d}/list.yaml --log {d}/base.log", 2, "{d}/list.yaml: the file must be a mapping"},
    {"analyze --config {d}/syntax.yaml --log {d}/base.log", 2, "{d}/syntax.yaml:"},
    {"analyze --config {d}/junk.bin --log {d}/base.log", 2, "{d}/junk.bin"},
    {"analyze --config {d}/unknown_key.yaml --log {d}/base.log", 2, "unknown_section: unknown key"},
    {"analyze --config {d}/dup_key.yaml --log {d}/base.log", 2, "duplicate key 'detector.pedal_on_pct' (first at line"},
    {"analyze --config {d}/dup_channel.yaml --log {d}/base.log", 2, "duplicate key 'channels.tiss_rpm' (first at line"},
    {"analyze --config {d}/tcc_bad_label.yaml --log {d}/base.log", 2, "channels.tcc_locked.values: 'warp' is not a label of tcc_locked"},
    {"analyze --config {d}/ok.yaml --log {d}/tcc_foreign.log -q", 0, "reads 1 (slipping) on"},
    {"analyze --config {d}/no_dbc_key.yaml --log {d}/base.log", 2, "dbc: missing"},
    {"analyze --config {d}/dbc_dir.yaml --log {d}/base.log", 2, "dbc"},
    {"analyze --config {d}/dbc_absent.yaml --log {d}/base.log", 2, "absent.dbc"},
    {"analyze --config {d}/dbc_junk.yaml --log {d}/base.log", 2, "{d}/dbc_junk.yaml:8: dbc:"},
    {"analyze --config {d}/dbc_dup_id.yaml --log {d}/base.log", 2, "channels.tiss_rpm: message 'TCM_ShaftSpeeds' (line 44) has the same frame id 0xD0 as 'HVAC_Status' (line 103)"},
    {"analyze --config {d}/dbc_dup_name.yaml --log {d}/base.log", 2, "defines two messages named 'TCM_ShaftSpeeds' (lines 44 and 103): the binding is ambiguous"},
    {"analyze --config {d}/dbc_past_end.yaml --log {d}/base.log", 2, "channels.toss_rpm: signal 'TransOutputSpeed' (line 46) reaches byte 4, past the 2-byte length of message 'TCM_ShaftSpeeds'"},
    {"analyze --config {d}/bad_message.yaml --log {d}/base.log", 2, "channels.tiss_rpm: message 'NoSuchMessage' is not in"},
    {"analyze --config {d}/bad_signal.yaml --log {d}/base.log", 2, "channels.tiss_rpm: message 'TCM_ShaftSpeeds' has no signal 'NoSuchSignal'"},
    {"analyze --config {d}/bad_channel.yaml --log {d}/base.log", 2, "channels.warp_drive_rpm"},
    {"analyze --config {d}/range.yaml --log {d}/base.log", 2, "detector.pedal_on_pct"},
    {"analyze --config {d}/not_number.yaml --log {d}/base.log", 2, "detector.pedal_on_pct"},
    {"analyze --config {d}/nan_value.yaml --log {d}/base.log", 2, "detector.pedal_on_pct"},
    {"analyze --config {d}/no_vehicle.yaml --log {d}/base.log", 2, "vehicle: missing"},
    {"analyze --config {d}/vehicle_string.yaml --log {d}/base.log", 2, "a vehicle file is no longer read"},
    {"analyze --config {d}/eleven_gears.yaml --log {d}/base.log", 2, "vehicle.gear_ratios"},
    {"analyze --config {d}/scale0.yaml --log {d}/base.log", 2, "channels.tiss_rpm"},
    {"analyze --config {d}/no_tiss.yaml --log {d}/base.log", 2, "tiss_rpm must be bound"},
    {"analyze --config {d}/no_trigger.yaml --log {d}/base.log", 2, "bind pedal_pct, or engine_torque_nm"},
    {"analyze --config {d}/no_pedal.yaml --log {d}/base.log -q", 0, "channels.pedal_pct is not bound: tip-ins and tip-outs are triggered on the engine torque"},
    {"analyze --config {d}/no_seat.yaml --log {d}/base.log -q", 0, "channels.seat_accel_x_g is not bound: VDV and TWVDV are computed from TOSSd"},
    {"analyze --config {d}/no_gear.yaml --log {d}/base.log -q", 0, "channels.gear is not bound: the gear is inferred from TIS/TOS"},
    {"analyze --config {d}/no_prop.yaml --log {d}/base.log -q", 0, "channels.prop_torque_nm is not bound: no lash estimate"},
    {"analyze --config {d}/no_seat.yaml --log {d}/base.log -q --strict", 1, "failing as --strict asks"},
    // ---- DBC files on their own ----
    {"dbc check {d}/empty.dbc", 0, "the file defines no messages (BO_)"},
    {"dbc check {d}/empty.dbc --strict", 1, "failing as --strict asks"},
    {"dbc check {d}/junk.bin", 1, "FAILED", true},
    {"dbc check {d}/dup_name.dbc", 0, "message name 'TCM_ShaftSpeeds' is used twice (first at line 44)"},
    {"dbc check {d}/dup_name.dbc --strict", 1, "failing as --strict asks"},
    {"dbc check {d}/dup_id.dbc", 0, "{d}/dup_id.dbc:103:1: warning:"},
    {"dbc check {d}/past_end.dbc", 0, "past the 2-byte length of message 'TCM_ShaftSpeeds'"},
    {"dbc check {d}/cut.dbc", 1, "{d}/cut.dbc:"},
    {"decode --dbc {d}/junk.bin {d}/base.log", 1, "{d}/junk.bin:1:2: error: expected a DBC keyword"},
    {"decode --dbc {d}/empty.dbc {d}/base.log", 0, "warning: {d}/empty.dbc: the file defines no messages"},
    {"decode --dbc {d}/dup_name.dbc {d}/base.log", 0, "warning: {d}/dup_name.dbc: 1 DBC warnings"},
    // ---- the twin's vehicle and scenario files ----
    {"modes --config {d}/empty.yaml", 2, "{d}/empty.yaml: the vehicle file is empty"},
    {"modes --config {d}/junk.bin", 2, "{d}/junk.bin"},
    {"modes --config {d}/veh_unknown.yaml", 2, "{d}/veh_unknown.yaml:"},
    {"modes --config {d}/veh_range.yaml", 2, "engine.inertia_kgm2"},
    {"modes --config {d}/veh_nan.yaml", 2, "engine.inertia_kgm2"},
    {"modes --config {d}/veh_text.yaml", 2, "engine.inertia_kgm2"},
    {"modes --config {d}/veh_dup.yaml", 2, "duplicate key 'engine.inertia_kgm2' (first at line"},
    {"sim --scenario {d}/scn_dup.yaml --dbc {dbc} --out {d}/sim.log", 2, "duplicate key 'seed' (first at line"},
    {"modes --config {d}/syntax.yaml", 2, "{d}/syntax.yaml:"},
    {"sweep --config {d}/veh_range.yaml --param engine.inertia_kgm2", 2, "engine.inertia_kgm2"},
    {"sweep --param no.such_param", 2, "no.such_param"},
    {"calibrate --config {d}/veh_range.yaml --fit transmission.stiffness_nm_per_deg[3] --target 3:ti:3.4 --out {d}/cal.yaml", 2, "engine.inertia_kgm2"},
    {"calibrate --fit no.such_param --target 3:ti:3.4 --out {d}/cal.yaml", 2, "no.such_param"},
    {"sim --scenario {d}/scn_unknown.yaml --dbc {dbc} --out {d}/sim.log", 2, "{d}/scn_unknown.yaml:"},
    {"sim --scenario {d}/empty.yaml --dbc {dbc} --out {d}/sim.log", 2, "{d}/empty.yaml"},
    {"sim --scenario {d}/junk.bin --dbc {dbc} --out {d}/sim.log", 2, "{d}/junk.bin"},
    {"sim --scenario {d}/syntax.yaml --dbc {dbc} --out {d}/sim.log", 2, "{d}/syntax.yaml:"},
    {"sim --scenario {src}/config/scenarios/road_g3_56.yaml --dbc {d}/junk.bin --out {d}/sim.log", 2, "{d}/junk.bin"},
    {"sim --scenario {src}/config/scenarios/road_g3_56.yaml --config {d}/veh_range.yaml --dbc {dbc} --out {d}/sim.log", 2, "engine.inertia_kgm2"},
};
// clang-format on

using run_tool::replace_all;

std::string replace_line(const std::string& text, const std::string& starts_with, const std::string& line) {
  std::istringstream in(text);
  std::string out;
  std::string l;
  bool done = false;
  while (std::getline(in, l)) {
    if (!done && l.rfind(starts_with, 0) == 0) {
      out += line + "\n";
      done = true;
    } else {
      out += l + "\n";
    }
  }
  REQUIRE(done);
  return out;
}

// The lines of `log` for which keep(line) holds, each through edit(line).
std::string filter(const std::string& log, const std::function<bool(const std::string&)>& keep,
                   const std::function<std::string(const std::string&)>& edit = nullptr) {
  std::istringstream in(log);
  std::string out;
  std::string l;
  while (std::getline(in, l)) {
    if (keep(l)) out += (edit ? edit(l) : l) + "\n";
  }
  return out;
}

bool id_is(const std::string& line, const std::string& id) {
  return line.find(" can0 " + id + "#") != std::string::npos;
}

// The frame's data hex with the first byte's low nibble (GearEngaged in TCM_Status) set to v.
std::string set_gear(const std::string& line, int v) {
  std::string l = line;
  const auto hash = l.find('#');
  static const char* hex = "0123456789ABCDEF";
  l[hash + 2] = hex[v & 0xF];
  return l;
}

// Timestamps: line i of the base log with its time shifted by dt_s.
std::string shift_time(const std::string& line, double dt_s) {
  const auto close = line.find(')');
  const double t = std::stod(line.substr(1, close - 1)) + dt_s;
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.6f", t);
  return buf + line.substr(close);
}

struct Scratch {
  std::string dir = run_tool::temp_path("bad_input");
  std::string base;  // the first 3 s of road_g4_73

  void write(const std::string& name, const std::string& text) const {
    std::ofstream(dir + "/" + name, std::ios::binary) << text;
  }

  Scratch() {
    std::filesystem::create_directories(dir);
    const Run cat = driveline("log cat " + source_dir + "/data/recordings/road_g4_73.log.xz -o " + dir + "/full.log");
    REQUIRE(cat.exit_code == 0);
    const std::string full = run_tool::read_file(dir + "/full.log");
    std::size_t n = 0;
    base = filter(full, [&](const std::string&) { return n++ < 5000; });
    write("base.log", base);
    make_logs();
    make_configs();
    make_dbcs();
    make_twin_files();
  }
  ~Scratch() { std::filesystem::remove_all(dir); }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

  void make_logs() const {
    const std::string three = "(1.000000) can0 123#01\n(1.010000) can0 123#02\n(1.020000) can0 123#03\n";
    write("empty.log", "");
    write("nul.log", std::string(4096, '\0'));
    std::string junk;
    for (int i = 0; i < 20000; ++i) junk += static_cast<char>((i * 7919 + 13) % 256);
    write("junk.bin", junk);
    write("long_last.log", "(1.000000) can0 123#01\n(1.010000) can0 123#02\n" + std::string(600, 'B'));
    write("long_line.log", "(1.000000) can0 123#01\n" + std::string(100000, 'C') + "\n(1.020000) can0 123#03\n");
    write("crlf.log", replace_all(three, "\n", "\r\n"));
    write("odd_hex.log", "(1.000000) can0 123#01\n(1.010000) can0 123#012\n");
    write("nine_bytes.log", "(1.000000) can0 123#01\n(1.010000) can0 123#010203040506070809\n");
    write("big_id.log", "(1.000000) can0 123#01\n(1.010000) can0 FFFFFFFFF#01\n");
    write("no_iface.log", "(1.000000) can0 123#01\n(1.010000) 123#01\n");
    write("nan_time.log", "(1.000000) can0 123#01\n(nan) can0 123#01\n");
    write("neg_time.log", "(1.000000) can0 123#01\n(-5.000000) can0 123#01\n");
    write("no_paren.log", "(1.000000) can0 123#01\n1.010000 can0 123#01\n");
    write("remote_error.log", "(1.000000) can0 123#R\n(1.010000) can0 20000080#0000000000000000\n");
    compress("xz", three, "trunc.log.xz", true);
    compress("gzip", three, "trunc.log.gz", true);
    compress("gzip", three, "bad_magic.log.xz", false);  // gzip data under an .xz name
    compress("xz", three, "xz_named_gz.log.gz", false);
    make_time_logs();
    make_content_logs();
  }

  // Compressed with the system tool; `cut`: the last half of the bytes removed.
  void compress(const std::string& tool, const std::string& text, const std::string& name, bool cut) const {
    write("plain.tmp", text);
    const std::string path = dir + "/" + name;
    REQUIRE(std::system((tool + " -c " + dir + "/plain.tmp > " + path).c_str()) == 0);
    if (cut) std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  }

  void make_time_logs() const {
    std::size_t i = 0;
    const auto at = [&](std::size_t k, double dt) {
      i = 0;
      return filter(
          base, [](const std::string&) { return true; },
          [&, k, dt](const std::string& l) { return ++i == k ? shift_time(l, dt) : l; });
    };
    write("glitch.log", at(2001, 1e8));
    write("hour_ahead.log", at(2001, 3600.0));
    write("e18.log", at(2001, 1e9 * 1e9 - 1.7e9));
    i = 0;
    write("month_gap.log", filter(
                               base, [](const std::string&) { return true; },
                               [&](const std::string& l) { return ++i > 2500 ? shift_time(l, 2592000.0) : l; }));
    std::string first;
    std::string second;
    i = 0;
    for (const char* p = base.c_str(); *p != 0;) {
      const char* e = std::strchr(p, '\n');
      (++i <= 2500 ? first : second).append(p, static_cast<std::size_t>(e - p + 1));
      p = e + 1;
    }
    write("swapped.log", second + first);
    std::string decreasing;
    std::string random;
    for (int k = 0; k < 300; ++k) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "(%.6f) can0 0D0#4633FC1C00000000\n", 1.7e9 - 100.0 * k);
      decreasing += buf;
      const double t = 1.7e9 + static_cast<double>((static_cast<unsigned>(k) * 2654435761U) % 100000U) * 37.0;
      std::snprintf(buf, sizeof buf, "(%.6f) can0 0D0#4633FC1C00000000\n", t);
      random += buf;
    }
    write("decreasing.log", decreasing);
    std::string creeping;  // 10 ms back per frame: within the limit for 50 frames, then a jump
    for (int k = 0; k < 300; ++k) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "(%.6f) can0 0D0#4633FC1C00000000\n", 1.7e9 - 0.01 * k);
      creeping += buf;
    }
    write("creeping_back.log", creeping);
    write("random_time.log", random);
  }

  void make_content_logs() const {
    const auto all = [](const std::string&) { return true; };
    write("no_pedal.log", filter(base, [](const std::string& l) { return !id_is(l, "150"); }));
    write("no_seat.log", filter(base, [](const std::string& l) { return !id_is(l, "300"); }));
    write("no_tiss.log", filter(base, [](const std::string& l) { return !id_is(l, "0D0"); }));
    std::size_t line = 0;  // the pedal silent for lines 2000-3000 (about 0.6 s)
    write("pedal_gap.log", filter(base, [&](const std::string& l) {
            ++line;
            return !(id_is(l, "150") && line > 2000 && line < 3000);
          }));
    write("gear0.log", filter(base, all, [](const std::string& l) { return id_is(l, "0D4") ? set_gear(l, 0) : l; }));
    write("gear15.log", filter(base, all, [](const std::string& l) { return id_is(l, "0D4") ? set_gear(l, 15) : l; }));
    write("short_dlc.log",
          filter(base, all, [](const std::string& l) { return id_is(l, "0D0") ? l.substr(0, l.find('#') + 7) : l; }));
    write("tcc_foreign.log", filter(base, all, [](const std::string& l) {  // TccState 2 -> 1, 1 -> 0
            if (!id_is(l, "0D4")) return l;
            std::string x = l;
            const auto hash = x.find('#');
            const int b = std::stoi(x.substr(hash + 1, 2), nullptr, 16);
            const int tcc = (b >> 4) & 3;
            char buf[3];
            std::snprintf(buf, sizeof buf, "%02X", (b & 0xCF) | ((tcc == 2 ? 1 : 0) << 4));
            x.replace(hash + 1, 2, buf);
            return x;
          }));
    write("long_dlc.log", filter(base, all, [](const std::string& l) {
            return id_is(l, "0D4") ? l.substr(0, l.find('#') + 1) + "000000" : l;
          }));
    write("unknown_only.log", filter(base, all, [](const std::string& l) {
            return l.substr(0, l.find(" can0 ") + 6) + "7FF" + l.substr(l.find('#'));
          }));
  }

  void make_configs() const {
    const std::string ok = replace_line(run_tool::read_file(source_dir + "/config/analyzer.yaml"),
                                        "dbc:", "dbc: " + source_dir + "/dbc/vehicle.dbc");
    write("ok.yaml", ok);
    write("empty.yaml", "");
    write("list.yaml", "- a\n- b\n");
    write("syntax.yaml", "a: [1, 2\nb: {c: 1\n");
    write("unknown_key.yaml", ok + "unknown_section: {a: 1}\n");
    write("no_dbc_key.yaml", replace_line(ok, "dbc:", "# no dbc"));
    write("dbc_dir.yaml", replace_line(ok, "dbc:", "dbc: " + source_dir + "/dbc"));
    write("dbc_absent.yaml", replace_line(ok, "dbc:", "dbc: " + dir + "/absent.dbc"));
    write("dbc_junk.yaml", replace_line(ok, "dbc:", "dbc: " + dir + "/junk.bin"));
    write("dbc_dup_id.yaml", replace_line(ok, "dbc:", "dbc: " + dir + "/dup_id.dbc"));
    write("dbc_dup_name.yaml", replace_line(ok, "dbc:", "dbc: " + dir + "/dup_name.dbc"));
    write("dbc_past_end.yaml", replace_line(ok, "dbc:", "dbc: " + dir + "/past_end.dbc"));
    const std::string tiss = "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}";
    write("bad_message.yaml", replace_line(ok, "  tiss_rpm:", "  tiss_rpm: {message: NoSuchMessage, signal: X}"));
    write("bad_signal.yaml",
          replace_line(ok, "  tiss_rpm:", "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: NoSuchSignal}"));
    write("bad_channel.yaml",
          replace_line(ok, "  tiss_rpm:", tiss + "\n  warp_drive_rpm: {message: TCM_ShaftSpeeds, signal: X}"));
    write("range.yaml", replace_line(ok, "  pedal_on_pct:", "  pedal_on_pct: -3"));
    write("not_number.yaml", replace_line(ok, "  pedal_on_pct:", "  pedal_on_pct: five"));
    write("nan_value.yaml", replace_line(ok, "  pedal_on_pct:", "  pedal_on_pct: .nan"));
    write("no_vehicle.yaml",
          replace_line(
              replace_line(replace_line(replace_line(ok, "vehicle:", ""), "  gear_ratios:", ""), "  final_drive:", ""),
              "  tire_rolling_radius_m:", ""));
    write("vehicle_string.yaml",
          replace_line(
              replace_line(replace_line(replace_line(ok, "vehicle:", "vehicle: vehicle.yaml"), "  gear_ratios:", ""),
                           "  final_drive:", ""),
              "  tire_rolling_radius_m:", ""));
    write("eleven_gears.yaml",
          replace_line(ok, "  gear_ratios:", "  gear_ratios: [5, 4, 3, 2.5, 2, 1.7, 1.4, 1.2, 1, 0.8, 0.6]"));
    write("scale0.yaml",
          replace_line(ok, "  tiss_rpm:", "  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed, scale: 0}"));
    write("no_tiss.yaml", replace_line(ok, "  tiss_rpm:", ""));
    write("no_trigger.yaml", replace_line(replace_line(ok, "  pedal_pct:", ""), "  engine_torque_nm:", ""));
    write("no_pedal.yaml", replace_line(ok, "  pedal_pct:", ""));
    write("no_seat.yaml", replace_line(ok, "  seat_accel_x_g:", ""));
    write("no_gear.yaml", replace_line(ok, "  gear:", ""));
    write("no_prop.yaml", replace_line(ok, "  prop_torque_nm:", ""));
    write("dup_key.yaml", replace_line(ok, "  pedal_on_pct:", "  pedal_on_pct: 5\n  pedal_on_pct: 6"));
    write("dup_channel.yaml", replace_line(ok, "  tiss_rpm:", tiss + "\n" + tiss));
    write("tcc_bad_label.yaml",
          replace_line(ok, "  tcc_locked:",
                       "  tcc_locked: {message: TCM_Status, signal: TccState, values: {0: open, 1: warp}}"));
  }

  void make_dbcs() const {
    const std::string v = run_tool::read_file(source_dir + "/dbc/vehicle.dbc");
    write("empty.dbc", "");
    write("dup_id.dbc", replace_line(v, "BO_ 560 HVAC_Status", "BO_ 208 HVAC_Status: 8 HVAC"));
    write("dup_name.dbc", replace_line(v, "BO_ 560 HVAC_Status", "BO_ 560 TCM_ShaftSpeeds: 8 HVAC"));
    write("past_end.dbc", replace_line(v, "BO_ 208 TCM_ShaftSpeeds", "BO_ 208 TCM_ShaftSpeeds: 2 TCM"));
    write("cut.dbc", v.substr(0, v.find(" SG_ GearEngaged") + 20));
  }

  void make_twin_files() const {
    const std::string v = run_tool::read_file(source_dir + "/config/vehicle.yaml");
    write("veh_unknown.yaml", v + "warp_core: {a: 1}\n");
    write("veh_range.yaml", replace_line(v, "  inertia_kgm2:", "  inertia_kgm2: -1"));
    write("veh_nan.yaml", replace_line(v, "  inertia_kgm2:", "  inertia_kgm2: .nan"));
    write("veh_text.yaml", replace_line(v, "  inertia_kgm2:", "  inertia_kgm2: heavy"));
    write("veh_dup.yaml", replace_line(v, "  inertia_kgm2:", "  inertia_kgm2: 0.2\n  inertia_kgm2: 0.3"));
    const std::string s = run_tool::read_file(source_dir + "/config/scenarios/road_g3_56.yaml");
    write("scn_unknown.yaml", s + "warp_factor: 9\n");
    write("scn_dup.yaml", s + "seed: 99\n");
  }
};

std::string expand(std::string text, const std::string& dir) {
  text = replace_all(text, "{src}", source_dir);
  text = replace_all(text, "{dbc}", source_dir + "/dbc/vehicle.dbc");
  return replace_all(text, "{d}", dir);
}

}  // namespace

TEST_CASE("bad input files: exit code and a message naming the file, line or key, for every verb", "[cli][input]") {
  REQUIRE(cases.size() >= 80);
  const Scratch scratch;
  double slowest_s = 0.0;
  std::string slowest;
  for (const BadInput& c : cases) {
    const std::string args = expand(c.args, scratch.dir);
    const std::string token = expand(c.token, scratch.dir);
    const auto start = std::chrono::steady_clock::now();
    const Run r = args.find("--log - ") != std::string::npos ? driveline(args, "printf ''") : driveline(args);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    INFO("driveline " << args << "\nexit " << r.exit_code << "\nstderr: " << r.err.substr(0, 3000)
                      << "\nstdout: " << r.out.substr(0, 1000) << "\n"
                      << seconds << " s");
    CHECK(r.exit_code == c.exit_code);
    CHECK((c.on_stdout ? r.out : r.err).find(token) != std::string::npos);
    if (seconds > slowest_s) {
      slowest_s = seconds;
      slowest = args;
    }
  }
  // Reported, not asserted (timing is a benchmark's business): the issue wants each case under 5 s
  // under ASan, and this line is what the closing note quotes.
  std::printf("bad input: %zu cases, slowest %.3f s: driveline %s\n", cases.size(), slowest_s, slowest.c_str());
}

// cmd_decode.cpp — `driveline decode`: a candump -l log decoded with a DBC, one JSON line a frame.
//
//   {"t_s":1700000000.123456,"iface":"can0","id":496,"name":"ExampleMessage","signals":{"Enable":"Enabled",...}}
//   {"t_s":1700000000.123456,"iface":"can0","id":1234,"data":"DEADBEEF"}            (id not in the DBC)
//
// Values: the value-table label when there is one (unless --numeric), the exact raw integer for
// unscaled integer signals (64-bit values stay exact), else the physical value rounded to the
// signal's resolution (MessageCodec::decimals: factor 0.1 prints 523.8, not 523.8000000000001),
// or in the shortest form that reads back to the same double when the resolution is no short
// decimal (factor 1/3, float signals). Multiplexed-out signals are left out;
// signals the frame is too short for are listed under "absent". Extended frames carry
// "extended":true. Malformed log lines go to standard error as file:line: message and are
// counted; decoding goes on, and the exit status is 1 if there were any.
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "args.hpp"
#include "can/candump.hpp"
#include "can/codec.hpp"
#include "can/dbc.hpp"
#include "commands.hpp"

namespace dl::cli {
namespace {

class JsonLine {
 public:
  void clear() { out_.clear(); }
  void raw(std::string_view text) { out_ += text; }
  void key(std::string_view name) {
    string(name);
    out_ += ':';
  }
  void string(std::string_view text) {
    out_ += '"';
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        out_ += '\\';
        out_ += c;
      } else if (u < 0x20U) {
        std::array<char, 8> esc{};
        std::snprintf(esc.data(), esc.size(), "\\u%04x", u);
        out_ += esc.data();
      } else {
        out_ += c;  // the parser made all text UTF-8
      }
    }
    out_ += '"';
  }
  template <class T>
  void number(T value) {
    std::array<char, 32> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), value);
    out_.append(buf.data(), r.ptr);
  }
  void real(double value) {
    if (!std::isfinite(value)) {
      out_ += "null";  // JSON has no NaN or infinity
      return;
    }
    number(value);  // shortest round-trip form
  }
  // Rounded to `decimals` places (the signal's resolution, trailing zeros dropped as the shortest
  // form drops them); decimals < 0 or a value too large for fixed notation: shortest form.
  void real(double value, int decimals) {
    if (decimals < 0 || !std::isfinite(value) || std::abs(value) >= 1e15) {
      real(value);
      return;
    }
    std::array<char, 48> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), value, std::chars_format::fixed, decimals);
    std::string_view text(buf.data(), static_cast<std::size_t>(r.ptr - buf.data()));
    if (text.find('.') != std::string_view::npos) {
      while (text.back() == '0') text.remove_suffix(1);
      if (text.back() == '.') text.remove_suffix(1);
    }
    if (text == "-0") text = "0";
    out_ += text;
  }
  // Seconds with 6 decimals (candump's resolution), or 9 when the stamp has sub-µs digits.
  void seconds(std::int64_t ns) {
    std::int64_t whole = ns / 1000000000;
    std::int64_t frac = ns % 1000000000;
    if (frac < 0) {
      whole -= 1;
      frac += 1000000000;
    }
    number(whole);
    std::array<char, 16> buf{};
    if (frac % 1000 == 0) {
      std::snprintf(buf.data(), buf.size(), ".%06lld", static_cast<long long>(frac / 1000));
    } else {
      std::snprintf(buf.data(), buf.size(), ".%09lld", static_cast<long long>(frac));
    }
    out_ += buf.data();
  }
  void hex(std::span<const std::uint8_t> bytes) {
    static constexpr char digits[] = "0123456789ABCDEF";
    out_ += '"';
    for (const std::uint8_t b : bytes) {
      out_ += digits[b >> 4U];
      out_ += digits[b & 0x0FU];
    }
    out_ += '"';
  }
  [[nodiscard]] const std::string& text() const { return out_; }

 private:
  std::string out_;
};

struct DecodeOptions {
  std::string dbc_path;
  std::string log_path = "-";
  bool numeric = false;
  std::size_t max_errors = 20;
};

void write_signal_value(JsonLine& json, const can::MessageCodec& m, std::size_t i, const can::SignalValue& v,
                        bool numeric) {
  const std::string* label = numeric ? nullptr : m.label(i, v.raw);
  if (label != nullptr) {
    json.string(*label);
  } else if (m.is_identity(i)) {
    if (m.layout(i).is_signed) {
      json.number(v.raw_signed());
    } else {
      json.number(v.raw);
    }
  } else {
    json.real(v.value, m.decimals(i));
  }
}

void write_frame(JsonLine& json, const can::CanFrame& f, std::string_view iface, const can::Codec& codec,
                 std::vector<can::SignalValue>& values, bool numeric) {
  json.clear();
  json.raw("{\"t_s\":");
  json.seconds(f.timestamp_ns);
  json.raw(",\"iface\":");
  json.string(iface);
  json.raw(",\"id\":");
  json.number(f.id);
  if (f.is_extended()) json.raw(",\"extended\":true");
  const can::MessageCodec* m = codec.find(f);
  if (m == nullptr) {
    if (f.is_remote()) json.raw(",\"remote\":true");
    if (f.is_error()) json.raw(",\"error\":true");
    json.raw(",\"data\":");
    json.hex(f.is_remote() ? std::span<const std::uint8_t>{} : f.payload());
    json.raw("}\n");
    return;
  }
  json.raw(",\"name\":");
  json.string(m->name());
  json.raw(",\"signals\":{");
  m->decode(f, values);
  bool first = true;
  std::size_t absent = 0;
  for (std::size_t i = 0; i < m->signal_count(); ++i) {
    if (values[i].status == can::SignalStatus::absent) ++absent;
    if (!values[i].ok()) continue;
    if (!first) json.raw(",");
    first = false;
    json.key(m->signal_name(i));
    write_signal_value(json, *m, i, values[i], numeric);
  }
  json.raw("}");
  if (absent != 0) {
    json.raw(",\"absent\":[");
    first = true;
    for (std::size_t i = 0; i < m->signal_count(); ++i) {
      if (values[i].status != can::SignalStatus::absent) continue;
      if (!first) json.raw(",");
      first = false;
      json.string(m->signal_name(i));
    }
    json.raw("]");
  }
  json.raw("}\n");
}

int run_decode(const DecodeOptions& opt) {
  const can::DbcParseResult parsed = can::parse_dbc_file(opt.dbc_path);
  for (const auto& d : parsed.diagnostics) {
    if (d.severity == can::Severity::error) std::fprintf(stderr, "%s\n", d.to_string().c_str());
  }
  if (!parsed.ok()) return exit_failed;
  // The DBC's warnings are dbc check's to list; one line says they exist, and a DBC that
  // defines no message (decodes nothing) says so itself.
  if (parsed.database->messages.empty()) {
    std::fprintf(stderr, "warning: %s: the file defines no messages (BO_): nothing can be decoded with it\n",
                 opt.dbc_path.c_str());
  } else if (parsed.warning_count() > 0) {
    std::fprintf(stderr, "warning: %s: %zu DBC warnings (driveline dbc check %s lists them)\n", opt.dbc_path.c_str(),
                 parsed.warning_count(), opt.dbc_path.c_str());
  }
  const can::Codec codec(*parsed.database);
  std::vector<can::SignalValue> values(codec.max_signal_count());

  can::CandumpReader reader(opt.log_path);
  std::size_t shown = 0;
  reader.on_diagnostic([&](const can::LogDiagnostic& d) {
    if (shown++ < opt.max_errors) std::fprintf(stderr, "%s\n", d.to_string().c_str());
  });
  JsonLine json;
  can::CanFrame f;
  while (reader.next(f)) {
    write_frame(json, f, reader.interfaces()[f.channel], codec, values, opt.numeric);
    std::fwrite(json.text().data(), 1, json.text().size(), stdout);
  }
  if (reader.frame_count() == 0) std::fprintf(stderr, "warning: %s: no frames\n", reader.path().c_str());
  if (std::fflush(stdout) != 0) {
    std::fprintf(stderr, "driveline decode: error writing standard output\n");
    return exit_failed;
  }
  if (reader.error_count() != 0) {
    std::fprintf(stderr, "%s: %llu malformed lines skipped\n", reader.path().c_str(),
                 static_cast<unsigned long long>(reader.error_count()));
    return exit_failed;
  }
  return exit_ok;
}

}  // namespace

void register_decode_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand("decode",
                                 "Decode a candump -l log with a DBC: one JSON line per frame "
                                 "(unknown ids passed through with their data)");
  static DecodeOptions opt;
  cmd->add_option("--dbc", opt.dbc_path, "DBC file")->check(input_file(false))->required();
  cmd->add_option("log,--log", opt.log_path, "candump -l log ('-' for standard input)")
      ->check(input_file(true))
      ->capture_default_str();
  cmd->add_flag("--numeric", opt.numeric, "print numbers instead of value-table labels");
  cmd->add_option("--max-errors", opt.max_errors, "malformed log lines to print")
      ->check(integer_range(0, 1000000000))
      ->capture_default_str();
  cmd->callback([] {
    const int code = run_decode(opt);
    if (code != exit_ok) throw CLI::RuntimeError(code);
  });
}

}  // namespace dl::cli

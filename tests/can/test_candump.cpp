// test_candump.cpp — the candump -l reader and writer: exact forms, errors, round trips, can-utils.
#include <catch2/catch.hpp>

#include <unistd.h>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "can/candump.hpp"

namespace fs = std::filesystem;
using dl::can::CandumpLine;
using dl::can::CandumpReader;
using dl::can::CandumpWriter;
using dl::can::CanFrame;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Per process, removed at exit: ctest runs each test case as its own process, in parallel, and
// several of them write the same sample log.
struct TempDir {
  fs::path path = fs::temp_directory_path() / ("driveline-tests-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

fs::path temp_file(const std::string& name) {
  static const TempDir dir;
  return dir.path / name;
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

std::vector<CanFrame> read_all(CandumpReader& reader) {
  std::vector<CanFrame> frames;
  CanFrame f;
  while (reader.next(f)) frames.push_back(f);
  return frames;
}

int run(const std::string& cmd) { return std::system(cmd.c_str()); }

}  // namespace

TEST_CASE("every candump line form parses to the right fields and formats back identically") {
  struct Case {
    const char* line;
    std::uint32_t id;
    std::uint8_t flags;
    std::uint8_t len;
    std::uint8_t len8_dlc;
    std::vector<std::uint8_t> data;
  };
  using namespace dl::can;
  const std::vector<Case> cases = {
      {"(1700000000.123456) can0 123#DEADBEEF", 0x123, 0, 4, 0, {0xDE, 0xAD, 0xBE, 0xEF}},
      {"(1700000000.123456) can0 7FF#", 0x7FF, 0, 0, 0, {}},
      {"(1700000000.123456) can0 12345678#00", 0x12345678, flag_extended, 1, 0, {0x00}},
      {"(1700000000.123456) can0 00000001#0102", 0x1, flag_extended, 2, 0, {0x01, 0x02}},
      {"(1700000000.123456) can0 123#R", 0x123, flag_remote, 0, 0, {}},
      {"(1700000000.123456) can0 123#R5", 0x123, flag_remote, 5, 0, {}},
      {"(1700000000.123456) can0 123#R8_C", 0x123, flag_remote, 8, 12, {}},
      {"(1700000000.123456) can0 123#1122334455667788_E",
       0x123,
       0,
       8,
       14,
       {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88}},
      {"(1700000000.123456) can0 123##1DEADBEEF", 0x123, flag_fd | flag_brs, 4, 0, {0xDE, 0xAD, 0xBE, 0xEF}},
      {"(1700000000.123456) can0 123##3", 0x123, flag_fd | flag_brs | flag_esi, 0, 0, {}},
      {"(1700000000.123456) can0 123##4AA", 0x123, flag_fd | flag_fdf, 1, 0, {0xAA}},
      {"(1700000000.123456) can0 1ABCDEF0##0000102030405060708090A0B",
       0x1ABCDEF0,
       flag_extended | flag_fd,
       12,
       0,
       {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08, 0x09, 0x0A, 0x0B}},
      {"(1700000000.123456) can0 20000080#0000000000000000", 0x80, flag_error, 8, 0, {0, 0, 0, 0, 0, 0, 0, 0}},
      {"(0.000001) vcan12 001#FF", 0x001, 0, 1, 0, {0xFF}},
  };
  for (const auto& c : cases) {
    INFO(c.line);
    CandumpLine parsed;
    REQUIRE(parse_candump_line(c.line, parsed) == nullptr);
    CHECK(parsed.frame.timestamp_ns == (std::string(c.line).rfind("(0.", 0) == 0 ? 1000 : 1'700'000'000'123'456'000));
    CHECK(parsed.frame.id == c.id);
    CHECK(static_cast<int>(parsed.frame.flags) == static_cast<int>(c.flags));
    CHECK(static_cast<int>(parsed.frame.len) == static_cast<int>(c.len));
    CHECK(static_cast<int>(parsed.frame.len8_dlc) == static_cast<int>(c.len8_dlc));
    if (!parsed.frame.is_remote()) {
      REQUIRE(parsed.frame.len == c.data.size());
      CHECK(std::equal(c.data.begin(), c.data.end(), parsed.frame.data.begin()));
    }
    CHECK(format_candump_line(parsed.frame, parsed.iface) == c.line);
  }
}

TEST_CASE("lower-case hex, '.' separators, CRLF and direction suffixes are accepted") {
  CandumpLine p;
  REQUIRE(dl::can::parse_candump_line("(1.5) can0 1ab#de.ad.be.ef\r", p) == nullptr);
  CHECK(p.frame.id == 0x1AB);
  CHECK(p.frame.len == 4);
  CHECK(p.frame.timestamp_ns == 1'500'000'000);
  REQUIRE(dl::can::parse_candump_line("(1.000000) can0 123#11 R", p) == nullptr);
  CHECK(p.frame.len == 1);
  REQUIRE(dl::can::parse_candump_line("(1.000000) can0 123#11 T", p) == nullptr);
  CHECK(dl::can::parse_candump_line("(1.000000) can0 123#11 X", p) != nullptr);
}

TEST_CASE("malformed lines are rejected with a message naming the problem") {
  const std::vector<std::pair<const char*, const char*>> cases = {
      {"", "expected '('"},
      {"1700000000.1 can0 123#00", "expected '('"},
      {"(1700000000) can0 123#00", "expected '.'"},
      {"(1700000000.) can0 123#00", "fraction"},
      {"(1700000000.1234567890) can0 123#00", "more than 9 fraction digits"},
      {"(1700000000.1 can0 123#00", "expected ')'"},
      {"(9223372036.000000) can0 123#00", "seconds out of range"},
      {"(00000000001.000000) can0 123#00", "seconds out of range"},
      {"(1700000000.1)can0 123#00", "expected a space"},
      {"(1700000000.1) can0", "expected a space and a frame"},
      {"(1700000000.1) can0 123", "expected '#'"},
      {"(1700000000.1) can0 12#00", "3 (11-bit) or 8 (29-bit)"},
      {"(1700000000.1) can0 123456789#00", "longer than 8 hex digits"},
      {"(1700000000.1) can0 800#00", "above 7FF"},
      {"(1700000000.1) can0 G23#00", "hex digit in the CAN id"},
      {"(1700000000.1) can0 40000000#00", "flag bits above bit 28"},
      {"(1700000000.1) can0 123#0", "odd number of hex digits"},
      {"(1700000000.1) can0 123#0G", "hex digit in the data"},
      {"(1700000000.1) can0 123#001122334455667788", "longer than 8 bytes"},
      {"(1700000000.1) can0 123#00_9", "only allowed on 8-byte frames"},
      {"(1700000000.1) can0 123#0011223344556677_8", "must be 9..F"},
      {"(1700000000.1) can0 123#R9", "0..8"},
      {"(1700000000.1) can0 123##", "flags hex digit"},
      {"(1700000000.1) can0 123##8", "unknown CAN FD flag bits"},
      {"(1700000000.1) can0 123##0001122334455667788", "not a valid FD length"},
      {"(1700000000.1) can0 20000004##000", "cannot be CAN FD"},
      {"(1700000000.1) can0 123#00 trailing", "unexpected text"},
      {"(1700000000.1) averyveryveryverylonginterfacename0 123#00", "longer than 31"},
  };
  for (const auto& [line, expected] : cases) {
    INFO(line);
    CandumpLine p;
    const char* error = dl::can::parse_candump_line(line, p);
    REQUIRE(error != nullptr);
    CHECK_THAT(error, Catch::Contains(expected));
  }
}

TEST_CASE("the reader reports file:line for every bad line and still reads the rest") {
  const auto path = temp_file("mixed.log");
  std::string overlong = "(1.000000) can0 123#" + std::string(600, 'A');
  write_text(path,
             "(1.000000) can0 123#01\n"
             "garbage\n"
             "\n"
             "(2.000000) can0 124#02\r\n" +
                 overlong +
                 "\n"
                 "(3.000000) can0 12#03\n"
                 "(4.000000) can1 125#04");  // last line without a newline
  CandumpReader reader(path.string());
  const auto frames = read_all(reader);
  REQUIRE(frames.size() == 3);
  CHECK(frames[0].id == 0x123);
  CHECK(frames[1].id == 0x124);
  CHECK(frames[2].id == 0x125);
  CHECK(frames[2].channel == 1);
  CHECK(reader.interfaces() == std::vector<std::string>{"can0", "can1"});
  CHECK(reader.error_count() == 3);
  CHECK(reader.line_number() == 7);
  REQUIRE(reader.diagnostics().size() == 3);
  CHECK(reader.diagnostics()[0].to_string() == path.string() + ":2: expected '(' opening the timestamp");
  CHECK(reader.diagnostics()[1].line == 5);
  CHECK_THAT(reader.diagnostics()[1].message, Catch::Contains("longer than"));
  CHECK(reader.diagnostics()[2].line == 6);
}

TEST_CASE("a missing file is an error naming the file") {
  CHECK_THROWS_WITH(CandumpReader("/nonexistent/x.log"),
                    Catch::Contains("/nonexistent/x.log") && Catch::Contains("No such file"));
  CHECK_THROWS_WITH(CandumpWriter("/nonexistent/dir/x.log"), Catch::Contains("/nonexistent/dir/x.log"));
}

TEST_CASE("write(read(x)) == x on the corpus candump log") {
  const fs::path corpus = fs::path(DRIVELINE_SHARED_DIR) / "dbc-corpus/logs/candump.log";
  REQUIRE(fs::exists(corpus));
  CandumpReader reader(corpus.string());
  const auto out = temp_file("roundtrip.log");
  {
    CandumpWriter writer(out.string());
    CanFrame f;
    while (reader.next(f)) writer.write(f, reader.interfaces()[f.channel]);
    writer.close();
  }
  CHECK(reader.error_count() == 0);
  CHECK(reader.frame_count() == 12974);
  CHECK(slurp(out) == slurp(corpus));
}

TEST_CASE("random frames survive format -> parse exactly (property)") {
  std::mt19937_64 rng(20261214);
  for (int i = 0; i < 20000; ++i) {
    CanFrame f;
    f.timestamp_ns = static_cast<std::int64_t>(rng() % 4'000'000'000'000'000) * 1000;  // whole microseconds
    const auto kind = rng() % 5;
    if (kind == 0) {
      f.flags = dl::can::flag_extended;
      f.id = static_cast<std::uint32_t>(rng()) & dl::can::max_extended_id;
    } else {
      f.id = static_cast<std::uint32_t>(rng()) & dl::can::max_standard_id;
    }
    if (kind == 1) {
      f.flags |= dl::can::flag_fd;
      f.flags |= static_cast<std::uint8_t>((rng() % 8) << 4);  // BRS, ESI, FDF
      f.len = dl::can::fd_dlc_to_len(static_cast<std::uint8_t>(rng() % 16));
    } else if (kind == 2) {
      f.flags |= dl::can::flag_remote;
      f.len = static_cast<std::uint8_t>(rng() % 9);
      if (f.len == 8) f.len8_dlc = static_cast<std::uint8_t>(rng() % 2 ? 9 + rng() % 7 : 0);
    } else {
      f.len = static_cast<std::uint8_t>(rng() % 9);
      if (f.len == 8 && rng() % 4 == 0) f.len8_dlc = static_cast<std::uint8_t>(9 + rng() % 7);
    }
    if (!f.is_remote()) {
      for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    }
    const std::string line = dl::can::format_candump_line(f, "can0");
    CandumpLine p;
    INFO(line);
    REQUIRE(dl::can::parse_candump_line(line, p) == nullptr);
    REQUIRE(p.frame == f);
  }
}

TEST_CASE("can-utils log2asc and asc2log accept what we write") {
  REQUIRE(run("command -v log2asc >/dev/null && command -v asc2log >/dev/null") == 0);  // package can-utils
  const auto log = temp_file("interop.log");
  std::vector<CanFrame> written;
  {
    CandumpWriter writer(log.string());
    std::mt19937_64 rng(7);
    for (int i = 0; i < 500; ++i) {
      CanFrame f;
      f.timestamp_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(i) * 1'000'000;
      f.id = static_cast<std::uint32_t>(rng()) & dl::can::max_standard_id;
      if (i % 7 == 0) {
        f.flags = dl::can::flag_extended;
        f.id = static_cast<std::uint32_t>(rng()) & dl::can::max_extended_id;
      }
      if (i % 11 == 0) {
        f.flags |= dl::can::flag_fd | dl::can::flag_brs;
        f.len = 16;
      } else {
        f.len = static_cast<std::uint8_t>(rng() % 9);
      }
      for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
      writer.write(f, "can0");
      written.push_back(f);
    }
    writer.close();
  }
  const auto asc = temp_file("interop.asc");
  const auto back = temp_file("interop-back.log");
  REQUIRE(run("log2asc -I " + log.string() + " -O " + asc.string() + " can0") == 0);
  REQUIRE(run("asc2log -I " + asc.string() + " -O " + back.string() + " 2>/dev/null") == 0);

  // The ASC file has one event line per frame with our id (hex) and data.
  std::ifstream asc_in(asc);
  std::string line;
  std::size_t events = 0;
  while (std::getline(asc_in, line)) events += (line.find(" Rx ") != std::string::npos) ? 1U : 0U;
  CHECK(events == written.size());

  // And asc2log gives back every frame: same ids, flags, data and spacing in time.
  CandumpReader reader(back.string());
  const auto frames = read_all(reader);
  CHECK(reader.error_count() == 0);
  REQUIRE(frames.size() == written.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    INFO("frame " << i);
    CHECK(frames[i].id == written[i].id);
    CHECK(frames[i].is_extended() == written[i].is_extended());
    CHECK(frames[i].is_fd() == written[i].is_fd());
    CHECK(frames[i].len == written[i].len);
    CHECK(std::equal(frames[i].data.begin(), frames[i].data.begin() + frames[i].len, written[i].data.begin()));
    CHECK(frames[i].timestamp_ns - frames[0].timestamp_ns == written[i].timestamp_ns - written[0].timestamp_ns);
  }
}

// ---- no silent loss: every byte becomes a frame or sits in a line reported as malformed --------

namespace {

// A line the grammar accepts however long it is: '.' may separate data bytes, so dots pad it
// to `length` characters exactly.
std::string dotted_line(std::size_t length, int second) {
  std::string line = "(" + std::to_string(second) + ".000000) can0 123#";
  line += std::string(length - line.size() - 2, '.') + "AB";
  return line;
}

struct Outcome {
  std::vector<CanFrame> frames;
  std::vector<std::uint64_t> error_lines;
  std::vector<std::string> messages;
};

Outcome read_outcome(const std::string& path, std::size_t chunk_bytes = dl::can::default_candump_chunk) {
  CandumpReader reader(path, chunk_bytes);
  Outcome o;
  reader.on_diagnostic([&](const dl::can::LogDiagnostic& d) {
    o.error_lines.push_back(d.line);
    o.messages.push_back(d.message);
  });
  o.frames = read_all(reader);
  CHECK(reader.error_count() == o.error_lines.size());
  return o;
}

// The slow, obviously correct reader: split on '\n', a line longer than max_candump_line
// (a CR before the newline not counted) is malformed, anything else is what the parser says,
// with interface names of printable ASCII only.
bool printable(std::string_view name) {
  return std::all_of(name.begin(), name.end(), [](char c) { return c > ' ' && c < 127; });
}

Outcome reference_outcome(const std::string& text) {
  Outcome o;
  std::size_t start = 0;
  std::uint64_t line_no = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + start, end - start);
    start = end + 1;
    ++line_no;
    if (line.empty() || line == "\r") continue;
    std::string_view content = line;
    if (content.back() == '\r') content.remove_suffix(1);
    CandumpLine p;
    if (content.size() > dl::can::max_candump_line || dl::can::parse_candump_line(line, p) != nullptr ||
        !printable(p.iface)) {
      o.error_lines.push_back(line_no);
    } else {
      o.frames.push_back(p.frame);
    }
  }
  return o;
}

void check_same(const Outcome& got, const Outcome& want) {
  CHECK(got.error_lines == want.error_lines);
  REQUIRE(got.frames.size() == want.frames.size());
  for (std::size_t i = 0; i < got.frames.size(); ++i) {
    INFO("frame " << i);
    CHECK(got.frames[i].timestamp_ns == want.frames[i].timestamp_ns);
    CHECK(got.frames[i].id == want.frames[i].id);
    CHECK(got.frames[i].len == want.frames[i].len);
  }
}

}  // namespace

TEST_CASE("an unterminated last line over max_candump_line is reported, not dropped") {
  const auto path = temp_file("overlong-last.log");
  write_text(path, "(1.000000) can0 123#01\n" + std::string(600, 'A'));
  const auto o = read_outcome(path.string());
  CHECK(o.frames.size() == 1);
  REQUIRE(o.error_lines == std::vector<std::uint64_t>{2});
  CHECK_THAT(o.messages[0], Catch::Contains("longer than 512 characters"));
}

TEST_CASE("a file of NUL bytes is reported as binary data on its line") {
  for (const std::size_t n : {std::size_t{100}, std::size_t{5000}, std::size_t{3U << 20}}) {
    INFO(n << " NUL bytes");
    const auto path = temp_file("nul.log");
    write_text(path, std::string(n, '\0'));
    const auto o = read_outcome(path.string());
    CHECK(o.frames.empty());
    REQUIRE(o.error_lines == std::vector<std::uint64_t>{1});
    CHECK_THAT(o.messages[0], Catch::Contains("NUL"));
  }
}

TEST_CASE("a line longer than max_candump_line is malformed wherever it is, even if the grammar takes it") {
  const auto path = temp_file("overlong-valid.log");
  write_text(path, dotted_line(512, 1) + "\n" + dotted_line(513, 2) + "\n" + dotted_line(512, 3) + "\r\n" +
                       dotted_line(4000, 4) + "\n(5.000000) can0 123#05\n");
  const auto o = read_outcome(path.string());
  REQUIRE(o.frames.size() == 3);
  CHECK(o.frames[0].timestamp_ns == 1'000'000'000);
  CHECK(o.frames[1].timestamp_ns == 3'000'000'000);
  CHECK(o.frames[2].timestamp_ns == 5'000'000'000);
  REQUIRE(o.error_lines == std::vector<std::uint64_t>{2, 4});
  CHECK(o.messages[0] == "line of 513 characters is longer than 512 characters");
  CHECK(o.messages[1] == "line of 4000 characters is longer than 512 characters");
}

TEST_CASE("NUL and control bytes inside a line are reported with their column") {
  const auto path = temp_file("binary-inside.log");
  using namespace std::string_literals;
  write_text(path,
             "(1.000000) can0 123#01\n"
             "(2.000000) ca\0n0 123#02\n"s
             "(3.000000) can0 123#03\0\n"s
             "(4.000000) can\x01 123#04\n"
             "(5.000000) can\x7f 123#05\n"
             "(6.000000) can0 123#06\n"
             "(7.000000) can\xC3\xA9 123#07\n");
  const auto o = read_outcome(path.string());
  REQUIRE(o.frames.size() == 2);
  CHECK(o.frames[1].timestamp_ns == 6'000'000'000);
  REQUIRE(o.error_lines == std::vector<std::uint64_t>{2, 3, 4, 5, 7});
  CHECK(o.messages[0] == "NUL byte at column 14 (binary data)");
  CHECK(o.messages[1] == "NUL byte at column 23 (binary data)");
  CHECK(o.messages[2] == "control byte 0x01 at column 15 (binary data)");
  CHECK(o.messages[3] == "control byte 0x7F at column 15 (binary data)");
  CHECK(o.messages[4] == "interface name has a byte that is not printable ASCII");
}

TEST_CASE("CR-LF logs and a final line without a newline read like LF logs") {
  const auto crlf = temp_file("crlf.log");
  write_text(crlf, "(1.000000) can0 123#01\r\n\r\n(2.000000) can0 123#02\r\n(3.000000) can0 123#03");
  const auto o = read_outcome(crlf.string());
  CHECK(o.error_lines.empty());
  REQUIRE(o.frames.size() == 3);
  CHECK(o.frames[2].timestamp_ns == 3'000'000'000);
  const auto bad_last = temp_file("bad-last.log");
  write_text(bad_last, "(1.000000) can0 123#01\r\n(2.000000) can0 123#0");
  const auto b = read_outcome(bad_last.string());
  CHECK(b.frames.size() == 1);
  CHECK(b.error_lines == std::vector<std::uint64_t>{2});
}

TEST_CASE("an empty file reads as no frames and no lines") {
  const auto path = temp_file("empty.log");
  write_text(path, "");
  CandumpReader reader(path.string());
  CHECK(read_all(reader).empty());
  CHECK(reader.error_count() == 0);
  CHECK(reader.line_number() == 0);
  CHECK(reader.frame_count() == 0);
}

TEST_CASE("long, overlong, CR-LF and binary lines across buffer refills read as the reference reader says (property)") {
  std::mt19937_64 rng(12);
  std::string text;
  int second = 1;
  while (text.size() < (5U << 20)) {
    const auto kind = rng() % 8;
    if (kind == 0) {
      text += dotted_line(500 + rng() % 13, second++);  // 500..512: a frame
    } else if (kind == 1) {
      text += dotted_line(513 + rng() % 600, second++);  // overlong
    } else if (kind == 2) {
      text += std::string(rng() % 1500, '\0');
    } else if (kind == 3) {
      text += dotted_line(512, second++) + "\r";  // 512 characters and CR-LF: a frame
    } else {
      text += "(" + std::to_string(second++) + ".000000) can0 123#0102";
    }
    text += rng() % 50 == 0 ? "\r\n" : "\n";
  }
  text += dotted_line(300, second);  // unterminated
  const auto path = temp_file("refills.log");
  write_text(path, text);
  const Outcome want = reference_outcome(text);
  // Small chunks put a refill inside many lines, at every kind of place in them.
  for (const std::size_t chunk :
       {dl::can::default_candump_chunk, std::size_t{2048}, std::size_t{2053}, std::size_t{4096}}) {
    INFO("chunk " << chunk);
    check_same(read_outcome(path.string(), chunk), want);
  }
}

// ---- compressed logs: .xz and .gz read as the plain log, by their bytes, streaming ------------

namespace {

// Compresses with the command line tools (packages xz-utils, gzip): an encoder independent of
// the reader's liblzma / zlib decoding.
fs::path compressed(const fs::path& plain, const std::string& tool, const std::string& name) {
  const fs::path out = temp_file(name);
  REQUIRE(run(tool + " -c " + plain.string() + " > " + out.string()) == 0);
  return out;
}

// A log of a few MiB (several reads) with a malformed line and a second interface.
fs::path sample_log() {
  const fs::path path = temp_file("sample.log");
  CandumpWriter writer(path.string());
  std::mt19937_64 rng(31);
  for (int i = 0; i < 80000; ++i) {
    CanFrame f;
    f.timestamp_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(i) * 250'000;
    f.id = static_cast<std::uint32_t>(rng()) & dl::can::max_standard_id;
    f.len = static_cast<std::uint8_t>(rng() % 9);
    for (std::size_t b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    writer.write(f, i % 3 == 0 ? "can1" : "can0");
  }
  writer.close();
  std::ofstream(path, std::ios::app) << "not a frame\n(9.000000) can0 123#11\n";
  return path;
}

const fs::path& sample() {
  static const fs::path p = sample_log();
  return p;
}

void check_same_log(const Outcome& got, const Outcome& want) {
  CHECK(got.error_lines == want.error_lines);
  CHECK(got.messages == want.messages);
  REQUIRE(got.frames.size() == want.frames.size());
  CHECK(got.frames == want.frames);
}

std::string cut(const std::string& bytes, std::size_t n) { return bytes.substr(0, n); }

}  // namespace

TEST_CASE(".xz and .gz logs read exactly as the plain log, told by their bytes, not their name") {
  const Outcome plain = read_outcome(sample().string());
  REQUIRE(plain.frames.size() == 80001);
  REQUIRE(plain.error_lines == std::vector<std::uint64_t>{80001});
  for (const auto& [tool, name] : {std::pair{"xz", "sample.log.xz"}, std::pair{"gzip", "sample.log.gz"},
                                   std::pair{"gzip", "gzip-named-plain.log"}, std::pair{"xz -1", "xz-named.txt"}}) {
    INFO(tool << " -> " << name);
    const fs::path z = compressed(sample(), tool, name);
    for (const std::size_t chunk : {dl::can::default_candump_chunk, std::size_t{2048}}) {
      INFO("chunk " << chunk);
      check_same_log(read_outcome(z.string(), chunk), plain);
    }
    CandumpReader reader(z.string());
    read_all(reader);
    CHECK(reader.line_number() == 80002);
    CHECK(reader.interfaces() == std::vector<std::string>{"can1", "can0"});
  }
  const fs::path named_xz = temp_file("plain-named.log.xz");  // a plain log named .xz is plain
  fs::copy_file(sample(), named_xz, fs::copy_options::overwrite_existing);
  check_same_log(read_outcome(named_xz.string()), plain);
}

TEST_CASE("a compressed log on standard input (a pipe) reads as the plain log") {
  const Outcome plain = read_outcome(sample().string());
  for (const char* tool : {"xz", "gzip"}) {
    INFO(tool);
    const std::string bytes = slurp(compressed(sample(), tool, "stdin.log.z"));
    int fds[2];
    REQUIRE(::pipe(fds) == 0);
    const int saved_stdin = ::dup(0);
    REQUIRE(::dup2(fds[0], 0) == 0);
    ::close(fds[0]);
    std::thread writer([&] {
      std::size_t done = 0;
      while (done < bytes.size()) {
        const ssize_t n = ::write(fds[1], bytes.data() + done, std::min<std::size_t>(bytes.size() - done, 65536));
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
      }
      ::close(fds[1]);
    });
    Outcome got;
    {
      CandumpReader reader("-");
      reader.on_diagnostic([&](const dl::can::LogDiagnostic& d) {
        got.error_lines.push_back(d.line);
        got.messages.push_back(d.message);
        CHECK(d.file == "<stdin>");
      });
      got.frames = read_all(reader);
    }
    writer.join();
    ::dup2(saved_stdin, 0);
    ::close(saved_stdin);
    std::clearerr(stdin);
    check_same_log(got, plain);
  }
}

TEST_CASE("a truncated .xz gives the frames before the cut, then one error naming the file, line and byte") {
  const Outcome plain = read_outcome(sample().string());
  const std::string xz = slurp(compressed(sample(), "xz", "whole.log.xz"));
  for (const std::size_t n : {xz.size() / 2, xz.size() - 1, std::size_t{6}, std::size_t{20}}) {
    INFO("first " << n << " of " << xz.size() << " bytes");
    const fs::path path = temp_file("truncated.log.xz");
    write_text(path, cut(xz, n));
    CandumpReader reader(path.string());
    const auto frames = read_all(reader);
    REQUIRE(!reader.diagnostics().empty());
    const auto& d = reader.diagnostics().back();
    // Before it at most the log's own malformed line, when the cut came after it.
    CHECK(reader.error_count() == reader.diagnostics().size());
    CHECK(reader.diagnostics().size() <= 2);
    CHECK(reader.diagnostics().front().line == (reader.diagnostics().size() == 2 ? 80001U : d.line));
    CHECK(d.file == path.string());
    CHECK(d.message == "xz: the file ends inside the compressed stream (truncated) at compressed byte " +
                           std::to_string(n) + "; nothing after this point is read");
    // On the line the cut went through, or the next one when it fell between lines.
    CHECK(d.line >= reader.line_number());
    CHECK(d.line <= reader.line_number() + 1);
    REQUIRE(frames.size() <= plain.frames.size());
    CHECK(std::equal(frames.begin(), frames.end(), plain.frames.begin()));
    if (n == xz.size() / 2) CHECK(frames.size() > plain.frames.size() / 4);
  }
}

TEST_CASE("a corrupted .gz gives the frames before the damage, then an error naming the file and byte") {
  const Outcome plain = read_outcome(sample().string());
  const std::string gz = slurp(compressed(sample(), "gzip", "whole.log.gz"));
  SECTION("a wrong CRC in the trailer: every frame, then the check fails") {
    std::string bad = gz;
    bad[bad.size() - 6] = static_cast<char>(bad[bad.size() - 6] ^ 0x5A);
    const fs::path path = temp_file("bad-crc.log.gz");
    write_text(path, bad);
    CandumpReader reader(path.string());
    const auto frames = read_all(reader);
    CHECK(frames == plain.frames);
    REQUIRE(reader.diagnostics().size() == 2);  // the log's own malformed line, then the CRC
    CHECK(reader.diagnostics()[1].to_string() ==
          path.string() + ":80003: gzip: incorrect data check at compressed byte " + std::to_string(gz.size() - 4) +
              "; nothing after this point is read");
  }
  SECTION("damaged deflate data in the middle: the frames before it, the error last") {
    std::string bad = gz;
    for (std::size_t i = gz.size() / 2; i < gz.size() / 2 + 64; ++i) bad[i] = static_cast<char>(0xFF);
    const fs::path path = temp_file("bad-middle.log.gz");
    write_text(path, bad);
    const Outcome o = read_outcome(path.string());  // every diagnostic: garbage lines may come first
    const auto& frames = o.frames;
    REQUIRE(!o.messages.empty());
    CHECK_THAT(o.messages.back(), Catch::StartsWith("gzip: ") && Catch::Contains(" at compressed byte ") &&
                                      Catch::EndsWith("; nothing after this point is read"));
    REQUIRE(frames.size() > plain.frames.size() / 4);
    CHECK(std::equal(plain.frames.begin(), plain.frames.begin() + static_cast<std::ptrdiff_t>(plain.frames.size() / 4),
                     frames.begin()));
    CHECK(frames.size() < plain.frames.size());
  }
}

TEST_CASE("concatenated gzip members and xz streams read whole, as gzip -dc and xz -dc read them") {
  const fs::path a = temp_file("part-a.log");
  const fs::path b = temp_file("part-b.log");
  write_text(a, "(1.000000) can0 123#01\n(2.000000) can0 123#02");  // a member may end mid-line
  write_text(b, "03\n(3.000000) can1 124#04\n");
  const fs::path whole = temp_file("whole.log");
  write_text(whole, slurp(a) + slurp(b));
  const Outcome want = read_outcome(whole.string());
  REQUIRE(want.frames.size() == 3);
  for (const char* tool : {"gzip", "xz"}) {
    INFO(tool);
    const fs::path joined = temp_file("joined.log.z");
    write_text(joined, slurp(compressed(a, tool, "a.z")) + slurp(compressed(b, tool, "b.z")));
    check_same_log(read_outcome(joined.string()), want);
  }
}

TEST_CASE("a log compressed with a format we do not read says so once, on line 1") {
  const fs::path path = temp_file("log.zst");
  write_text(path, std::string("\x28\xB5\x2F\xFD") + std::string(5000, 'x'));
  const auto o = read_outcome(path.string());
  CHECK(o.frames.empty());
  REQUIRE(o.error_lines == std::vector<std::uint64_t>{1});
  CHECK_THAT(o.messages[0], Catch::StartsWith("zstd-compressed log: only xz and gzip are decompressed"));
}

// test_dbc_parser.cpp — the DBC parser against the shared corpus, its constructs one by one, its
// errors (file:line:column and what was expected) and its warnings for real-world defects.
#include <catch2/catch.hpp>

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "can/dbc.hpp"
#include "test_dbc_corpus.hpp"

using namespace dl::can;
using dl::can::test::corpus_db;
using dl::can::test::corpus_files;
using dl::can::test::corpus_parse;

namespace {

const DbcDiagnostic* find_diagnostic(const DbcParseResult& r, Severity severity, const std::string& text) {
  for (const auto& d : r.diagnostics) {
    if (d.severity == severity && d.message.find(text) != std::string::npos) return &d;
  }
  return nullptr;
}

std::string all_diagnostics(const DbcParseResult& r) {
  std::string out;
  for (const auto& d : r.diagnostics) out += d.to_string() + "\n";
  return out;
}

// Counts as SOURCES.md gives them: every BO_ (pseudo-message included) and every SG_.
struct CorpusCount {
  const char* file;
  std::size_t messages;
  std::size_t signals;
};

}  // namespace

TEST_CASE("every corpus DBC parses", "[dbc][corpus]") {
  // Files expected to fail, with the reason. Empty: every file in the corpus parses.
  const std::map<std::string, std::string> expected_failures{};
  const std::vector<std::string> files = corpus_files();
  REQUIRE(files.size() >= 53);  // SOURCES.md lists 26 opendbc + 27 cantools files
  std::size_t parsed = 0;
  for (const auto& file : files) {
    INFO(file);
    const DbcParseResult& r = corpus_parse(file);
    const auto expected = expected_failures.find(file);
    if (expected != expected_failures.end()) {
      REQUIRE_FALSE(r.ok());
      CHECK(find_diagnostic(r, Severity::error, expected->second) != nullptr);
      continue;
    }
    INFO(all_diagnostics(r));
    CHECK(r.ok());
    CHECK(r.error_count() == 0);
    parsed += r.ok() ? 1U : 0U;
    // Every diagnostic names file:line:column, except the whole-file notes (encoding, no messages).
    for (const auto& d : r.diagnostics) {
      if (d.message.find("not valid UTF-8") != std::string::npos) continue;
      if (d.message.find("defines no messages") != std::string::npos) continue;
      CHECK(d.line > 0);
      CHECK(d.column > 0);
      CHECK(d.file.find(file) != std::string::npos);
    }
  }
  CHECK(parsed + expected_failures.size() == files.size());
}

TEST_CASE("corpus message and signal counts match SOURCES.md", "[dbc][corpus]") {
  const std::vector<CorpusCount> counts{
      {"cantools/motohawk.dbc", 1, 3},
      {"cantools/foobar.dbc", 5, 8},
      {"cantools/abs.dbc", 18, 89},
      {"cantools/vehicle.dbc", 217, 462},
      {"cantools/issue_62.dbc", 1, 18},
      {"cantools/multiplex_2.dbc", 4, 19},
      {"cantools/multiplex_choices.dbc", 3, 29},
      {"cantools/long_names.dbc", 10, 13},
      {"opendbc/ESR.dbc", 80, 868},
      {"opendbc/toyota_2017_ref_pt.dbc", 143, 1315},
      {"opendbc/tesla_can.dbc", 44, 572},
      {"opendbc/hyundai_2015_ccan.dbc", 113, 1154},
      {"opendbc/ford_lincoln_base_pt.dbc", 331, 2150},
      {"opendbc/bmw_e9x_e8x.dbc", 326, 165},
      {"opendbc/vw_mqbevo.dbc", 136, 1198},
      {"opendbc/gm_global_a_lowspeed_1818125.dbc", 367, 3210},
      {"opendbc/rivian_primary_actuator.dbc", 67, 392},
  };
  for (const auto& c : counts) {
    INFO(c.file);
    const Database& db = corpus_db(c.file);
    std::size_t signals = 0;
    for (const auto& m : db.messages) signals += m.signals.size();
    CHECK(db.messages.size() == c.messages);
    CHECK(signals == c.signals);
  }
}

TEST_CASE("corpus files keep the constructs SOURCES.md says they exercise", "[dbc][corpus]") {
  SECTION("foobar: escaped quote, BO_TX_BU_, SIG_GROUP_, BA_REL_, FD, float32, cycle time") {
    const Database& db = corpus_db("cantools/foobar.dbc");
    CHECK(db.version == "2.0");
    REQUIRE(db.nodes.size() == 4);
    CHECK(db.nodes[1].name == "BAR");
    CHECK(db.nodes[1].comment == "fam \"1\"");
    const Message* bar = db.find_message(0x12332, true);
    REQUIRE(bar != nullptr);
    CHECK(bar->transmitters == std::vector<std::string>{"FOO", "BAR"});
    CHECK(bar->signals[0].value_type == ValueType::float32);
    const Message* fum = db.find_message("Fum");
    REQUIRE(fum != nullptr);
    REQUIRE(fum->signal_groups.size() == 1);
    CHECK(fum->signal_groups[0].name == "SigGroupName");
    CHECK(fum->signal_groups[0].signals == std::vector<std::string>{"Fam", "Fum"});
    CHECK(fum->cycle_time_ms == 1);
    CHECK(db.find_message("Foo")->cycle_time_ms == 100);  // BA_DEF_DEF_ "GenMsgCycleTime" 100
    CHECK(db.relation_attributes.size() == 2);
    CHECK(db.relation_attributes[0].signal == "Bar");
    CHECK(std::get<std::int64_t>(db.relation_attributes[0].value) == 200);
    const Message* fd = db.find_message("CanFd");
    REQUIRE(fd != nullptr);
    CHECK(fd->is_fd);
    CHECK(fd->length == 64);
    CHECK_FALSE(db.find_message("Foo")->is_fd);  // VFrameFormat 1 = ExtendedCAN
    CHECK(db.find_message("Foo")->signals[1].comment == "Bar.");
  }
  SECTION("long_names: System*LongSymbol replace the short names everywhere") {
    const Database& db = corpus_db("cantools/long_names.dbc");
    const Message* m = db.find_message(1, false);
    REQUIRE(m != nullptr);
    CHECK(m->name == "M1234567890123456789012345678901");  // no long name given
    CHECK(m->transmitter == "N1234567890123456789012345678901");
    CHECK(m->signals[0].name == "SS12345678901234567890123456789012332");
    CHECK(m->signals[0].short_name == "SS1234567890123456789012345_0000");
    CHECK(m->signals[2].receivers == std::vector<std::string>{"N123456789012345678901234567890123"});
    CHECK(db.find_message(0, false)->name == "M123456789012345678901234567890123");
    CHECK(db.find_message(2, false)->transmitter == "N12345678901234567890123456789012");
    CHECK(db.nodes[0].name == "NN123456789012345678901234567890123");
    const Message* three = db.find_message(3, false);
    REQUIRE(three->signal_groups.size() == 1);
    CHECK(three->signal_groups[0].signals ==
          std::vector<std::string>{"SS1234567890123456789012345678901233", "SSS12345678901234567890123456789012"});
    CHECK(db.environment_variables[0].name == "E12345678901234567890123456789012");
  }
  SECTION("CP1252 and Latin-1 text becomes UTF-8") {
    const DbcParseResult& r = corpus_parse("cantools/cp1252.dbc");
    REQUIRE(r.ok());
    CHECK(r.database->converted_from_cp1252);
    const std::string& c = r.database->nodes.at(0).comment;
    CHECK(c.find("\xE2\x82\xAC") != std::string::npos);  // 0x80 -> U+20AC EURO SIGN
    CHECK(c.find("\xC5\xB8") != std::string::npos);      // 0x9F -> U+0178
    CHECK(c.find("\xC3\xBF") != std::string::npos);      // 0xFF -> U+00FF
    const Database& choices = corpus_db("cantools/choices.dbc");
    CHECK(choices.converted_from_cp1252);
    const Database& psa = corpus_db("opendbc/psa_aee2010_r3.dbc");  // already UTF-8: untouched
    CHECK_FALSE(psa.converted_from_cp1252);
  }
  SECTION("emc32: environment variables with comments") {
    const Database& db = corpus_db("cantools/emc32.dbc");
    REQUIRE(db.environment_variables.size() == 17);
    const EnvironmentVariable& az = db.environment_variables[11];
    CHECK(az.name == "EMC_Azimuth");
    CHECK(az.minimum == -180);
    CHECK(az.maximum == 400);
    CHECK(az.unit == "deg");
    CHECK(az.ev_id == 12);
    CHECK(az.access_type == "DUMMY_NODE_VECTOR0");
    CHECK(az.comment == "Elevation Head");
  }
  SECTION("the pseudo-message is kept and flagged") {
    const Database& db = corpus_db("cantools/issue_62.dbc");
    REQUIRE(db.messages.size() == 1);
    CHECK(db.messages[0].is_pseudo);
    CHECK(db.messages[0].signals.size() == 18);
    CHECK(db.find_message(db.messages[0].id, true) == nullptr);
  }
  SECTION("vw_pq Motor_2: a bare lowercase m is the multiplexor, with a warning") {
    const DbcParseResult& r = corpus_parse("opendbc/vw_pq.dbc");
    const Message* m = r.database->find_message("Motor_2");
    REQUIRE(m != nullptr);
    const std::int32_t mux = m->signal_index("MO2_Mp_Code");
    CHECK(m->signals[static_cast<std::size_t>(mux)].is_multiplexor);
    const Signal* code = m->find_signal("MO2_Getr_Code");
    CHECK(code->multiplexor == mux);
    CHECK(code->mux_ranges.size() == 1);
    CHECK(code->mux_ranges[0].low == 2);
    const DbcDiagnostic* w = find_diagnostic(r, Severity::warning, "bare 'm'");
    REQUIRE(w != nullptr);
    CHECK(w->line == 394);
  }
  SECTION("multiplex_2: nested multiplexors resolve through SG_MUL_VAL_") {
    const Database& db = corpus_db("cantools/multiplex_2.dbc");
    const Message* m = db.find_message("Extended");
    REQUIRE(m != nullptr);
    const Signal* s1 = m->find_signal("S1");
    CHECK(s1->is_multiplexor);
    CHECK(s1->is_multiplexed);
    CHECK(s1->multiplexor == m->signal_index("S0"));
    const Signal* s4 = m->find_signal("S4");
    CHECK(s4->multiplexor == m->signal_index("S1"));
    const Message* shared = db.find_message("Shared");
    const Signal* s1s = shared->find_signal("S1");
    REQUIRE(s1s->mux_ranges.size() == 2);
    CHECK(s1s->mux_ranges[1].low == 3);
    CHECK(shared->find_signal("S2")->mux_ranges[0].high == 5);
  }
  SECTION("floating point value types") {
    const Database& db = corpus_db("cantools/floating_point.dbc");
    CHECK(db.find_message("Message1")->signals[0].value_type == ValueType::float64);
    CHECK(db.find_message("Message2")->signals[0].value_type == ValueType::float32);
  }
  SECTION("ford: VFrameFormat default ExtendedCAN_FD and 64-byte frames") {
    const Database& db = corpus_db("opendbc/ford_lincoln_base_pt.dbc");
    std::size_t longer = 0;
    for (const auto& m : db.messages) {
      CHECK(m.is_fd);  // every message: explicit StandardCAN_FD or the ExtendedCAN_FD default
      longer += m.length > 8 ? 1U : 0U;
    }
    CHECK(longer == 31);
  }
  SECTION("mazda: a signal past the DLC is a warning on its line") {
    const DbcParseResult& r = corpus_parse("opendbc/mazda_3_2019.dbc");
    const DbcDiagnostic* w = find_diagnostic(r, Severity::warning, "'NEW_SIGNAL_4' reaches byte 10");
    REQUIRE(w != nullptr);
    CHECK(w->line == 310);
  }
}

namespace {

struct ErrorCase {
  const char* name;
  std::string text;
  std::uint32_t line;
  std::uint32_t column;
  const char* message;
};

const char* const one_message = "BO_ 1 M: 8 N\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" N\n";

}  // namespace

TEST_CASE("malformed DBC text gives file:line:column errors naming what was expected", "[dbc][errors]") {
  const std::vector<ErrorCase> cases{
      {"missing ':' after message name", "BO_ 100 Foo 8 Node\n", 1, 13,
       "expected ':' after the message name, found '8'"},
      {"bad byte order", "BO_ 100 Foo: 8 Node\n SG_ Sig : 0|8@2+ (1,0) [0|0] \"\" Node\n", 2, 16,
       "expected byte order 0 (Motorola) or 1 (Intel) after '@', found '2'"},
      {"unterminated string", "VERSION \"abc\n", 1, 9, "unterminated string"},
      {"signal before any message", " SG_ Sig : 0|8@1+ (1,0) [0|0] \"\" Node\n", 1, 2, "SG_ before any BO_"},
      {"zero-length signal", "BO_ 1 M: 8 N\n SG_ S : 0|0@1+ (1,0) [0|0] \"\" N\n", 2, 12,
       "signal 'S' has length 0; expected 1..64 bits"},
      {"65-bit signal", "BO_ 1 M: 8 N\n SG_ S : 0|65@1+ (1,0) [0|0] \"\" N\n", 2, 12, "has length 65"},
      {"bad multiplexer indicator", "BO_ 1 M: 8 N\n SG_ S mX : 0|8@1+ (1,0) [0|0] \"\" N\n", 2, 8,
       "expected ':' or a multiplexer indicator (M, mN, mNM) after signal 'S', found 'mX'"},
      {"unknown comment object", "CM_ XX_ 1 \"a\";\n", 1, 5, "expected BU_, BO_, SG_ or EV_ after CM_, found 'XX_'"},
      {"unknown attribute type", "BA_DEF_ BO_ \"X\" WORD;\n", 1, 17,
       "expected an attribute type (INT, HEX, FLOAT, STRING, ENUM), found 'WORD'"},
      {"range without '-'", std::string(one_message) + "SG_MUL_VAL_ 1 S S 1 2;\n", 3, 21,
       "expected '-' between the ends of a multiplexor range, found '2'"},
      {"columns count characters, not bytes", "CM_ \"\xC3\xA4\" x;\n", 1, 9,
       "expected ';' at the end of CM_, found 'x'"},
      {"Latin-1 text counts one column per character", "CM_ \"\xE4\" x;\n", 1, 9, "expected ';' at the end of CM_"},
      {"a number where a keyword belongs", "123 ;\n", 1, 1, "expected a DBC keyword"},
      {"VAL_ running into end of file", std::string(one_message) + "VAL_ 1 S 0 \"a\" 1 \"b\"", 3, 21,
       "expected ';' at the end of VAL_, found end of file"},
      {"id too large", "BO_ 99999999999 M: 8 N\n", 1, 5, "the message id after BO_ is too large"},
      {"CRLF line endings count lines", "BO_ 1 M: 8 N\r\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" N\r\nBO_ 2 X 8 N\r\n", 3, 9,
       "expected ':' after the message name"},
      {"factor not a number", "BO_ 1 M: 8 N\n SG_ S : 0|8@1+ (x,0) [0|0] \"\" N\n", 2, 18,
       "expected the factor, found 'x'"},
      {"missing unit string", "BO_ 1 M: 8 N\n SG_ S : 0|8@1+ (1,0) [0|0] N\n", 2, 29,
       "expected the unit string (a quoted string), found 'N'"},
      {"SIG_VALTYPE_ 3", std::string(one_message) + "SIG_VALTYPE_ 1 S : 3;\n", 3, 20,
       "expected value type 0, 1 or 2 in SIG_VALTYPE_, found 3"},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const DbcParseResult r = parse_dbc_string(c.text, "bad.dbc");
    INFO(all_diagnostics(r));
    CHECK_FALSE(r.ok());
    REQUIRE(r.error_count() == 1);
    const DbcDiagnostic& e = r.diagnostics.back();
    CHECK(e.severity == Severity::error);
    CHECK(e.file == "bad.dbc");
    CHECK(e.line == c.line);
    CHECK(e.column == c.column);
    CHECK(e.message.find(c.message) != std::string::npos);
    CHECK(e.to_string().rfind("bad.dbc:" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": error: ", 0) ==
          0);
  }
}

namespace {

struct WarningCase {
  const char* name;
  std::string text;
  std::uint32_t line;
  const char* message;
};

}  // namespace

TEST_CASE("real-world defects are warnings, and the file still parses", "[dbc][warnings]") {
  const std::string sig = " SG_ S : 0|8@1+ (1,0) [0|0] \"\" N\n";
  const std::vector<WarningCase> cases{
      {"signal past the DLC", "BO_ 1 M: 2 N\n SG_ S : 8|16@1+ (1,0) [0|0] \"\" N\n", 2,
       "'S' reaches byte 3, past the 2-byte length of message 'M'"},
      {"Motorola signal past the DLC", "BO_ 1 M: 1 N\n SG_ S : 7|12@0+ (1,0) [0|0] \"\" N\n", 2, "reaches byte 2"},
      {"overlapping signals", "BO_ 1 M: 8 N\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" N\n SG_ B : 4|8@1+ (1,0) [0|0] \"\" N\n",
       1, "1 pair(s) of signals overlap without a multiplexor to separate them, first 'A' and 'B'"},
      {"message without signals", "BO_ 1 M: 8 N\n", 1, "message 'M' has no signals"},
      {"unknown section with ';' in a string", "FOO_BAR_ 1 2 \"x;\" 3;\n" + std::string(one_message), 1,
       "unknown section 'FOO_BAR_' skipped"},
      {"unmodelled section without ';'", "SGTYPE_ foo bar\n" + std::string(one_message), 1,
       "section 'SGTYPE_' skipped"},
      {"bare lowercase m",
       "BO_ 1 M: 8 N\n SG_ S m : 0|2@1+ (1,0) [0|0] \"\" N\n SG_ T m1 : 2|2@1+ (1,0) [0|0] \"\" N\n", 2,
       "bare 'm' as multiplexer indicator; read as 'M'"},
      {"comment on an unknown message", "CM_ BO_ 5 \"x\";\n", 1, "CM_ names unknown message id 5"},
      {"value table on an unknown signal", std::string(one_message) + "VAL_ 1 Q 0 \"a\";\n", 3,
       "VAL_ names unknown signal 'Q' in message 'M'"},
      {"float type on a 16-bit signal", "BO_ 1 M: 8 N\n SG_ S : 0|16@1+ (1,0) [0|0] \"\" N\nSIG_VALTYPE_ 1 S : 1;\n", 3,
       "is 16 bits but SIG_VALTYPE_ 1 needs 32"},
      {"mN without a multiplexor", "BO_ 1 M: 8 N\n SG_ S m1 : 0|8@1+ (1,0) [0|0] \"\" N\n", 2,
       "is multiplexed but the message has no multiplexor"},
      {"duplicate message id", std::string(one_message) + "BO_ 1 Again: 8 N\n" + sig, 3, "defined twice"},
      {"multiplexor loop",
       "BO_ 1 M: 8 N\n SG_ A m0M : 0|4@1+ (1,0) [0|0] \"\" N\n SG_ B m0M : 4|4@1+ (1,0) [0|0] \"\" N\n"
       "SG_MUL_VAL_ 1 A B 0-0;\nSG_MUL_VAL_ 1 B A 0-0;\n",
       3, "multiplexor chain of signal 'B' loops"},
      {"standard id above 0x7FF", "BO_ 4096 M: 8 N\n" + sig, 1, "above 0x7FF; treated as extended"},
      {"id wider than 29 bits", "BO_ 1075054137 M: 8 N\n" + sig, 1, "does not fit in 29 bits"},
      {"reversed mux range",
       "BO_ 1 M: 8 N\n SG_ A M : 0|4@1+ (1,0) [0|0] \"\" N\n SG_ B m0 : 4|4@1+ (1,0) [0|0] \"\" N\n"
       "SG_MUL_VAL_ 1 B A 5-3;\n",
       4, "is reversed"},
      {"length not a CAN FD step", "BO_ 1 M: 10 N\n" + sig, 1, "its frames carry 12 bytes"},
  };
  for (const auto& c : cases) {
    INFO(c.name);
    const DbcParseResult r = parse_dbc_string(c.text, "defect.dbc");
    INFO(all_diagnostics(r));
    REQUIRE(r.ok());
    const DbcDiagnostic* w = find_diagnostic(r, Severity::warning, c.message);
    REQUIRE(w != nullptr);
    CHECK(w->line == c.line);
    CHECK(w->column >= 1);
  }
}

TEST_CASE("multiplexed signals on separate pages do not count as overlapping", "[dbc][warnings]") {
  const DbcParseResult r = parse_dbc_string(
      "BO_ 1 M: 8 N\n SG_ Mux M : 0|4@1+ (1,0) [0|0] \"\" N\n SG_ A m0 : 8|8@1+ (1,0) [0|0] \"\" N\n"
      " SG_ B m1 : 8|8@1+ (1,0) [0|0] \"\" N\n SG_ C m1 : 16|8@1+ (1,0) [0|0] \"\" N\n",
      "mux.dbc");
  REQUIRE(r.ok());
  CHECK(r.warning_count() == 0);
  const Message& m = r.database->messages[0];
  CHECK(m.is_multiplexed());
  CHECK(m.signals[1].multiplexor == 0);
  CHECK(m.signals[2].mux_ranges[0].low == 1);
}

TEST_CASE("each construct lands in the model", "[dbc]") {
  const std::string text =
      "VERSION \"1.2\"\r\n"
      "// a comment line\r\n"
      "NS_ :\r\n\tNS_DESC_\r\n\tCM_\r\n\r\n"
      "BS_: 500 : 12,34\r\n"
      "BU_: ECU1 ECU2\r\n"
      "VAL_TABLE_ OnOff 1 \"On\" 0 \"Off\" ;\r\n"
      "BO_ 2147484672 Ext: 8 ECU1\r\n"
      " SG_ Speed : 7|16@0- (0.5,-10) [-100|100] \"km/h\" ECU2,ECU1\r\n"
      " SG_ Flag : 16|1@1+ (1,0) [0|1] \"\" ECU2\r\n"
      "BO_ 256 Std: 8 Vector__XXX\r\n"
      " SG_ Val : 0|8@1+ (1,0) [0|0] \"\" Vector__XXX\r\n"
      "BO_TX_BU_ 256 : ECU1,ECU2;\r\n"
      "EV_ Env1: 0 [0|10] \"V\" 3 7 DUMMY_NODE_VECTOR1 ECU1,ECU2;\r\n"
      "ENVVAR_DATA_ Env1: 4;\r\n"
      "CM_ \"network\";\r\n"
      "CM_ SG_ 2147484672 Speed \"first line\r\nsecond \\\"quoted\\\" \\\\ end\";\r\n"
      "CM_ BU_ ECU2 \"node two\";\r\n"
      "CM_ EV_ Env1 \"env\";\r\n"
      "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 10000;\r\n"
      "BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"r\",\"r\",\"r\",\"r\",\"r\",\"r\",\"r\","
      "\"r\",\"r\",\"r\",\"r\",\"r\",\"StandardCAN_FD\",\"ExtendedCAN_FD\";\r\n"
      "BA_DEF_ SG_ \"GenSigStartValue\" FLOAT -1e3 1E+3;\r\n"
      "BA_DEF_ \"BusType\" STRING ;\r\n"
      "BA_DEF_ BU_ \"NodeHex\" HEX 0 255;\r\n"
      "BA_DEF_DEF_ \"GenMsgCycleTime\" 50;\r\n"
      "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\r\n"
      "BA_ \"BusType\" \"CAN\";\r\n"
      "BA_ \"GenMsgCycleTime\" BO_ 256 20;\r\n"
      "BA_ \"VFrameFormat\" BO_ 2147484672 15;\r\n"
      "BA_ \"GenSigStartValue\" SG_ 2147484672 Speed -2.5;\r\n"
      "BA_ \"NodeHex\" BU_ ECU1 17;\r\n"
      "VAL_ 256 Val 2 \"Two\" -1 \"Minus one\" 1 \"One\" ;\r\n"
      "VAL_ Env1 0 \"Zero\" ;\r\n"
      "SIG_GROUP_ 2147484672 Grp 1 : Speed Flag;\r\n";
  const DbcParseResult r = parse_dbc_string(text, "all.dbc");
  INFO(all_diagnostics(r));
  REQUIRE(r.ok());
  CHECK(r.warning_count() == 0);
  const Database& db = *r.database;
  CHECK(db.version == "1.2");
  CHECK(db.new_symbols == std::vector<std::string>{"NS_DESC_", "CM_"});
  CHECK(db.baudrate == 500);
  CHECK(db.btr1 == 12);
  CHECK(db.btr2 == 34);
  REQUIRE(db.nodes.size() == 2);
  CHECK(db.nodes[1].comment == "node two");
  CHECK(std::get<std::int64_t>(db.nodes[0].attributes.at(0).value) == 17);
  REQUIRE(db.value_tables.size() == 1);
  CHECK(db.value_tables[0].labels[0].label == "On");
  CHECK(db.comment == "network");

  const Message* ext = db.find_message(0x400, true);
  REQUIRE(ext != nullptr);
  CHECK(ext->name == "Ext");
  CHECK(ext->dbc_id == 2147484672U);
  CHECK(ext->is_fd);                // VFrameFormat 15
  CHECK(ext->cycle_time_ms == 50);  // the default
  CHECK(ext->transmitter == "ECU1");
  const Signal& speed = ext->signals[0];
  CHECK(speed.start_bit == 7);
  CHECK(speed.length == 16);
  CHECK(speed.byte_order == ByteOrder::big_endian);
  CHECK(speed.is_signed);
  CHECK(speed.factor == 0.5);
  CHECK(speed.offset == -10);
  CHECK(speed.minimum == -100);
  CHECK(speed.maximum == 100);
  CHECK(speed.unit == "km/h");
  CHECK(speed.receivers == std::vector<std::string>{"ECU2", "ECU1"});
  CHECK(speed.comment == "first line\nsecond \"quoted\" \\ end");
  CHECK(std::get<double>(speed.attributes.at(0).value) == -2.5);
  CHECK(speed.pos.line == 11);
  CHECK(speed.pos.column == 2);
  CHECK(ext->signals[1].byte_order == ByteOrder::little_endian);
  REQUIRE(ext->signal_groups.size() == 1);
  CHECK(ext->signal_groups[0].repetitions == 1);

  const Message* std_msg = db.find_message(0x100, false);
  REQUIRE(std_msg != nullptr);
  CHECK_FALSE(std_msg->is_fd);
  CHECK(std_msg->cycle_time_ms == 20);
  CHECK(std_msg->transmitter.empty());  // Vector__XXX
  CHECK(std_msg->signals[0].receivers.empty());
  CHECK(std_msg->transmitters == std::vector<std::string>{"ECU1", "ECU2"});
  REQUIRE(std_msg->signals[0].value_labels.size() == 3);
  CHECK(*std_msg->signals[0].label_for(-1) == "Minus one");
  CHECK(std_msg->signals[0].label_for(7) == nullptr);
  CHECK(std_msg->pos.line == 13);

  const AttributeDefinition* start = db.find_attribute_definition("GenSigStartValue");
  REQUIRE(start != nullptr);
  CHECK(start->object == AttributeObject::signal);
  CHECK(start->type == AttributeType::floating);
  CHECK(start->minimum == -1000);
  CHECK(start->maximum == 1000);
  CHECK(db.find_attribute_definition("VFrameFormat")->enum_values.size() == 16);
  CHECK(db.find_attribute_definition("NodeHex")->type == AttributeType::hex);
  REQUIRE(db.environment_variables.size() == 1);
  const EnvironmentVariable& env = db.environment_variables[0];
  CHECK(env.initial_value == 3);
  CHECK(env.ev_id == 7);
  CHECK(env.access_nodes == std::vector<std::string>{"ECU1", "ECU2"});
  CHECK(env.data_size == 4U);
  CHECK(env.comment == "env");
  CHECK(env.value_labels.at(0).label == "Zero");
}

TEST_CASE("an unreadable file is an error naming the file", "[dbc][errors]") {
  const DbcParseResult r = parse_dbc_file("/nonexistent/dir/x.dbc");
  CHECK_FALSE(r.ok());
  REQUIRE(r.diagnostics.size() == 1);
  CHECK(r.diagnostics[0].file == "/nonexistent/dir/x.dbc");
  CHECK(r.diagnostics[0].message.find("cannot open") != std::string::npos);
}

TEST_CASE("text normalisation: UTF-8 kept, BOM dropped, anything else read as CP1252", "[dbc]") {
  bool converted = true;
  CHECK(dbc_text_to_utf8("\xEF\xBB\xBFVERSION \"\xC3\xA4\"", converted) == "VERSION \"\xC3\xA4\"");
  CHECK_FALSE(converted);
  CHECK(dbc_text_to_utf8("\xE4\x80", converted) == "\xC3\xA4\xE2\x82\xAC");
  CHECK(converted);
  // Overlong encodings and surrogates are not UTF-8.
  CHECK(dbc_text_to_utf8("\xC0\xAF", converted) == "\xC3\x80\xC2\xAF");
  CHECK(converted);
  CHECK(dbc_text_to_utf8("\xED\xA0\x80", converted) == "\xC3\xAD\xC2\xA0\xE2\x82\xAC");  // a surrogate
  CHECK(converted);
  CHECK(dbc_text_to_utf8("\xF0\x9F\x98\x80", converted).size() == 4);  // a 4-byte sequence is fine
  CHECK_FALSE(converted);
}

TEST_CASE("truncated and mangled corpus files never crash the parser", "[dbc][errors]") {
  std::ifstream in(dl::can::test::corpus_dir() + "/cantools/foobar.dbc", std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  REQUIRE(text.size() > 1000);
  std::mt19937 rng(12345);
  for (int i = 0; i < 300; ++i) {
    std::string mangled = text.substr(0, rng() % text.size());
    if (i % 2 == 1 && !mangled.empty()) mangled[rng() % mangled.size()] = static_cast<char>(rng() % 256);
    const DbcParseResult r = parse_dbc_string(mangled, "mangled.dbc");
    if (!r.ok()) {
      REQUIRE(r.error_count() == 1);
      CHECK(r.diagnostics.back().line >= 1);
      CHECK(r.diagnostics.back().column >= 1);
    }
  }
}

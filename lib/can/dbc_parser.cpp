// dbc_parser.cpp — the DBC grammar, one function per construct.
//
// The parser is a hand-written recursive descent over the (UTF-8) text with a one-character
// cursor; tokens are read on demand because the DBC grammar is context dependent ("0-5" is two
// numbers in SG_MUL_VAL_, "@1+" is a digit and a sign). Whitespace, newlines and `//` comments
// separate tokens. Keywords are reserved: a list of names (receivers, nodes) ends at the next
// keyword. A grammar error stops the parse with "expected ..., found ..." at its line:column;
// everything else (dangling references, sections we do not model) is a warning.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>

#include "can/dbc.hpp"
#include "can/dbc_internal.hpp"
#include "config/text.hpp"

namespace dl::can {
namespace {

using detail::DiagnosticSink;

struct ParseError {
  SourcePos pos;
  std::string message;
};

// Every keyword of the format (the NS_ list plus the sections themselves).
constexpr std::array<std::string_view, 35> keywords{"VERSION",
                                                    "NS_",
                                                    "NS_DESC_",
                                                    "BS_",
                                                    "BU_",
                                                    "BO_",
                                                    "SG_",
                                                    "EV_",
                                                    "CM_",
                                                    "BA_DEF_",
                                                    "BA_",
                                                    "VAL_",
                                                    "CAT_DEF_",
                                                    "CAT_",
                                                    "FILTER",
                                                    "BA_DEF_DEF_",
                                                    "EV_DATA_",
                                                    "ENVVAR_DATA_",
                                                    "SGTYPE_",
                                                    "SGTYPE_VAL_",
                                                    "BA_DEF_SGTYPE_",
                                                    "BA_SGTYPE_",
                                                    "SIG_TYPE_REF_",
                                                    "VAL_TABLE_",
                                                    "SIG_GROUP_",
                                                    "SIG_VALTYPE_",
                                                    "SIGTYPE_VALTYPE_",
                                                    "BO_TX_BU_",
                                                    "BA_DEF_REL_",
                                                    "BA_REL_",
                                                    "BA_DEF_DEF_REL_",
                                                    "BU_SG_REL_",
                                                    "BU_EV_REL_",
                                                    "BU_BO_REL_",
                                                    "SG_MUL_VAL_"};

bool is_keyword(std::string_view word) { return std::find(keywords.begin(), keywords.end(), word) != keywords.end(); }

bool is_ident_start(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool is_ident_char(char c) { return is_ident_start(c) || (c >= '0' && c <= '9'); }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

struct Number {
  double value = 0;
  bool integral = false;  // written without '.' or exponent
  bool negative = false;
  std::uint64_t magnitude = 0;  // valid when integral and it fits
  bool fits = false;
};

class Parser {
 public:
  Parser(std::string_view text, const DiagnosticSink& sink) : text_(text), sink_(sink) {}

  Database parse_database() {
    db_.file = sink_.file;
    for (skip_space(); !at_end(); skip_space()) parse_statement();
    return std::move(db_);
  }

 private:
  // ---- statements -------------------------------------------------------------------------
  void parse_statement() {
    const SourcePos pos = here();
    const std::string_view word = peek_identifier();
    if (word.empty()) fail(pos, "expected a DBC keyword (BO_, SG_, CM_, BA_, VAL_, ...), found " + describe_next());
    if (word == "VERSION") return parse_version();
    if (word == "NS_") return parse_new_symbols();
    if (word == "BS_") return parse_bit_timing();
    if (word == "BU_") return parse_nodes();
    if (word == "VAL_TABLE_") return parse_value_table();
    if (word == "BO_") return parse_message();
    if (word == "SG_") return parse_signal();
    if (word == "BO_TX_BU_") return parse_message_transmitters();
    if (word == "EV_") return parse_environment_variable();
    if (word == "ENVVAR_DATA_") return parse_environment_variable_data();
    if (word == "CM_") return parse_comment();
    if (word == "BA_DEF_" || word == "BA_DEF_REL_" || word == "BA_DEF_SGTYPE_") return parse_attribute_definition();
    if (word == "BA_DEF_DEF_" || word == "BA_DEF_DEF_REL_") return parse_attribute_default();
    if (word == "BA_") return parse_attribute();
    if (word == "BA_REL_") return parse_relation_attribute();
    if (word == "VAL_") return parse_value_description();
    if (word == "SIG_VALTYPE_") return parse_signal_value_type();
    if (word == "SIG_GROUP_") return parse_signal_group();
    if (word == "SG_MUL_VAL_") return parse_multiplexed_values();
    skip_unknown_section(pos, word);
  }

  // VERSION "text"
  void parse_version() {
    read_keyword("VERSION");
    db_.version = read_string("the version string after VERSION");
  }

  // NS_ : followed by the new-symbol names, one per indented line.
  void parse_new_symbols() {
    const SourcePos pos = read_keyword("NS_");
    expect_char(':', "after NS_");
    for (;;) {
      skip_space();
      const SourcePos at = here();
      const std::string_view word = peek_identifier();
      // Entries are on the NS_ line or indented; the next section starts in column 1.
      if (word.empty() || (at.line != pos.line && at.column == 1)) break;
      db_.new_symbols.emplace_back(word);
      advance(word.size());
    }
  }

  // BS_ : [baudrate : btr1 , btr2]
  void parse_bit_timing() {
    read_keyword("BS_");
    expect_char(':', "after BS_");
    skip_space();
    if (!is_digit(peek())) return;
    db_.baudrate = read_u32("the baudrate in BS_");
    expect_char(':', "after the baudrate in BS_");
    db_.btr1 = read_u32("BTR1 in BS_");
    expect_char(',', "between BTR1 and BTR2 in BS_");
    db_.btr2 = read_u32("BTR2 in BS_");
  }

  // BU_ : node node ...
  void parse_nodes() {
    read_keyword("BU_");
    expect_char(':', "after BU_");
    for (;;) {
      skip_space();
      const SourcePos pos = here();
      const std::string_view word = peek_identifier();
      if (word.empty() || is_keyword(word)) break;
      advance(word.size());
      if (find_node(word) != nullptr) {
        warn(pos, "node '" + std::string(word) + "' is listed twice in BU_");
        continue;
      }
      Node node;
      node.name = node.short_name = std::string(word);
      node.pos = pos;
      node_index_.emplace(node.short_name, db_.nodes.size());
      db_.nodes.push_back(std::move(node));
    }
  }

  // VAL_TABLE_ name { value "label" } ;
  void parse_value_table() {
    const SourcePos pos = read_keyword("VAL_TABLE_");
    ValueTable table;
    table.pos = pos;
    table.name = std::string(read_identifier("the value table name after VAL_TABLE_"));
    table.labels = read_value_labels("VAL_TABLE_");
    db_.value_tables.push_back(std::move(table));
  }

  // BO_ id name : length transmitter
  void parse_message() {
    const SourcePos pos = read_keyword("BO_");
    Message message;
    message.pos = pos;
    message.dbc_id = read_u32("the message id after BO_");
    message.name = message.short_name = std::string(read_identifier("the message name after the id"));
    expect_char(':', "after the message name");
    message.length = read_u32("the message length (bytes)");
    skip_space();
    const SourcePos tx_pos = here();
    const std::string_view transmitter = peek_identifier();
    if (transmitter.empty() || is_keyword(transmitter)) {
      warn(tx_pos, "message '" + message.name + "' names no transmitter");
    } else {
      advance(transmitter.size());
      if (transmitter != "Vector__XXX") message.transmitter = std::string(transmitter);
    }
    if (message_index_.count(message.dbc_id) != 0) {
      warn(pos, "message id " + std::to_string(message.dbc_id) + " ('" + message.name +
                    "') is defined twice; references go to the first");
    } else {
      message_index_.emplace(message.dbc_id, db_.messages.size());
    }
    db_.messages.push_back(std::move(message));
    signal_names_.emplace_back();
  }

  // SG_ name [M|mN|mNM] : start|length@order sign (factor,offset) [min|max] "unit" receivers
  void parse_signal() {
    const SourcePos pos = read_keyword("SG_");
    if (db_.messages.empty()) fail(pos, "SG_ before any BO_: a signal must follow its message");
    Signal signal;
    signal.pos = pos;
    signal.name = signal.short_name = std::string(read_identifier("the signal name after SG_"));
    parse_multiplexer_indicator(signal);
    expect_char(':', "after the signal name (or its multiplexer indicator)");
    signal.start_bit = read_u32("the start bit");
    expect_char('|', "between start bit and length");
    const SourcePos length_pos = next_pos();
    signal.length = read_u32("the signal length (bits)");
    if (signal.length < 1 || signal.length > 64) {
      fail(length_pos,
           "signal '" + signal.name + "' has length " + std::to_string(signal.length) + "; expected 1..64 bits");
    }
    expect_char('@', "after the signal length");
    const char order = read_char("byte order 0 (Motorola) or 1 (Intel) after '@'", "01");
    signal.byte_order = order == '0' ? ByteOrder::big_endian : ByteOrder::little_endian;
    signal.is_signed = read_char("'+' (unsigned) or '-' (signed) after the byte order", "+-") == '-';
    expect_char('(', "before the factor");
    signal.factor = read_double("the factor");
    expect_char(',', "between factor and offset");
    signal.offset = read_double("the offset");
    expect_char(')', "after the offset");
    expect_char('[', "before the minimum");
    signal.minimum = read_double("the minimum");
    expect_char('|', "between minimum and maximum");
    signal.maximum = read_double("the maximum");
    expect_char(']', "after the maximum");
    signal.unit = read_string("the unit string");
    signal.receivers = read_name_list();
    Message& message = db_.messages.back();
    const auto index = static_cast<std::int32_t>(message.signals.size());
    if (!signal_names_.back().emplace(signal.short_name, index).second) {
      warn(pos, "signal '" + signal.name + "' is defined twice in message '" + message.name + "'");
    }
    message.signals.push_back(std::move(signal));
  }

  // The token between the signal name and ':' — M, mN, mNM, or a bare lowercase m.
  void parse_multiplexer_indicator(Signal& signal) {
    skip_space();
    if (peek() == ':') return;
    const SourcePos pos = here();
    const std::string_view word = peek_identifier();
    const auto bad = [&] {
      fail(pos, "expected ':' or a multiplexer indicator (M, mN, mNM) after signal '" + signal.name + "', found " +
                    describe_next());
    };
    if (word.empty()) bad();
    if (word == "M") {
      signal.is_multiplexor = true;
    } else if (word == "m") {
      warn(pos, "signal '" + signal.name + "' uses a bare 'm' as multiplexer indicator; read as 'M'");
      signal.is_multiplexor = true;
    } else if (word[0] == 'm' && word.size() > 1 && is_digit(word[1])) {
      std::size_t end = 1;
      while (end < word.size() && is_digit(word[end])) ++end;
      const std::string_view rest = word.substr(end);
      if (!rest.empty() && rest != "M") bad();
      std::uint64_t value = 0;
      const auto result = std::from_chars(word.data() + 1, word.data() + end, value);
      if (result.ec != std::errc{}) fail(pos, "multiplexer value in '" + std::string(word) + "' is too large");
      signal.is_multiplexed = true;
      signal.is_multiplexor = rest == "M";
      signal.mux_ranges.push_back(MuxRange{value, value});
    } else {
      bad();
    }
    advance(word.size());
  }

  // BO_TX_BU_ id : node, node ;
  void parse_message_transmitters() {
    const SourcePos pos = read_keyword("BO_TX_BU_");
    const std::uint32_t id = read_u32("the message id after BO_TX_BU_");
    expect_char(':', "after the message id in BO_TX_BU_");
    std::vector<std::string> nodes = read_name_list();
    expect_char(';', "at the end of BO_TX_BU_");
    Message* message = message_for(id, pos, "BO_TX_BU_");
    if (message != nullptr) message->transmitters = std::move(nodes);
  }

  // EV_ name : type [min|max] "unit" initial id access_type node, node ;
  void parse_environment_variable() {
    const SourcePos pos = read_keyword("EV_");
    EnvironmentVariable ev;
    ev.pos = pos;
    ev.name = ev.short_name = std::string(read_identifier("the environment variable name after EV_"));
    expect_char(':', "after the environment variable name");
    ev.type = read_u32("the environment variable type (0 integer, 1 float, 2 string)");
    expect_char('[', "before the minimum of EV_");
    ev.minimum = read_double("the minimum of EV_");
    expect_char('|', "between minimum and maximum of EV_");
    ev.maximum = read_double("the maximum of EV_");
    expect_char(']', "after the maximum of EV_");
    ev.unit = read_string("the unit string of EV_");
    ev.initial_value = read_double("the initial value of EV_");
    ev.ev_id = read_u32("the id of EV_");
    ev.access_type = std::string(read_identifier("the access type of EV_ (DUMMY_NODE_VECTORn)"));
    ev.access_nodes = read_name_list();
    expect_char(';', "at the end of EV_");
    env_index_.emplace(ev.short_name, db_.environment_variables.size());
    db_.environment_variables.push_back(std::move(ev));
  }

  // ENVVAR_DATA_ name : size ;
  void parse_environment_variable_data() {
    const SourcePos pos = read_keyword("ENVVAR_DATA_");
    const std::string name(read_identifier("the environment variable name after ENVVAR_DATA_"));
    expect_char(':', "after the name in ENVVAR_DATA_");
    const std::uint32_t size = read_u32("the data size in ENVVAR_DATA_");
    expect_char(';', "at the end of ENVVAR_DATA_");
    EnvironmentVariable* ev = find_env_var(name);
    if (ev == nullptr) {
      warn(pos, "ENVVAR_DATA_ names unknown environment variable '" + name + "'");
    } else {
      ev->data_size = size;
    }
  }

  // CM_ [BU_ node | BO_ id | SG_ id signal | EV_ name] "text" ;
  void parse_comment() {
    const SourcePos pos = read_keyword("CM_");
    skip_space();
    std::string* target = nullptr;
    if (peek() == '"') {
      target = &db_.comment;
    } else {
      const SourcePos object_pos = here();
      const std::string_view object = read_identifier("BU_, BO_, SG_, EV_ or a string after CM_");
      target = comment_target(object, pos, object_pos);
    }
    std::string text = read_string("the comment string");
    expect_char(';', "at the end of CM_");
    if (target != nullptr) *target = std::move(text);
  }

  std::string* comment_target(std::string_view object, SourcePos pos, SourcePos object_pos) {
    if (object == "BU_") {
      const std::string_view name = read_identifier("the node name after CM_ BU_");
      Node* node = find_node(name);
      if (node == nullptr) warn(pos, "CM_ names unknown node '" + std::string(name) + "'");
      return node == nullptr ? nullptr : &node->comment;
    }
    if (object == "BO_") {
      Message* message = message_for(read_u32("the message id after CM_ BO_"), pos, "CM_");
      return message == nullptr ? nullptr : &message->comment;
    }
    if (object == "SG_") {
      Signal* signal = read_signal_reference(pos, "CM_");
      return signal == nullptr ? nullptr : &signal->comment;
    }
    if (object == "EV_") {
      const std::string_view name = read_identifier("the environment variable after CM_ EV_");
      EnvironmentVariable* ev = find_env_var(name);
      if (ev == nullptr) warn(pos, "CM_ names unknown environment variable '" + std::string(name) + "'");
      return ev == nullptr ? nullptr : &ev->comment;
    }
    fail(object_pos, "expected BU_, BO_, SG_ or EV_ after CM_, found '" + std::string(object) + "'");
  }

  // BA_DEF_ [BU_|BO_|SG_|EV_] "name" type ;   BA_DEF_REL_ [BU_SG_REL_|...] "name" type ;
  // BA_DEF_SGTYPE_ "name" type ;
  void parse_attribute_definition() {
    const SourcePos pos = here();
    const std::string keyword(read_identifier("BA_DEF_"));
    AttributeDefinition def;
    def.pos = pos;
    def.object = keyword == "BA_DEF_SGTYPE_" ? AttributeObject::signal_type : AttributeObject::network;
    skip_space();
    if (peek() != '"') def.object = read_object_kind(keyword == "BA_DEF_REL_");
    def.name = read_string("the attribute name in " + keyword);
    parse_attribute_type(def);
    expect_char(';', "at the end of " + keyword);
    if (db_.find_attribute_definition(def.name) != nullptr) {
      warn(pos, "attribute '" + def.name + "' is defined twice; the first definition is kept");
      return;
    }
    db_.attribute_definitions.push_back(std::move(def));
  }

  AttributeObject read_object_kind(bool relation) {
    const SourcePos pos = next_pos();
    const std::string_view kind =
        read_identifier(relation ? "BU_SG_REL_, BU_EV_REL_ or BU_BO_REL_" : "BU_, BO_, SG_, EV_ or the attribute name");
    if (!relation) {
      if (kind == "BU_") return AttributeObject::node;
      if (kind == "BO_") return AttributeObject::message;
      if (kind == "SG_") return AttributeObject::signal;
      if (kind == "EV_") return AttributeObject::env_var;
    } else {
      if (kind == "BU_SG_REL_") return AttributeObject::node_signal;
      if (kind == "BU_EV_REL_") return AttributeObject::node_env_var;
      if (kind == "BU_BO_REL_") return AttributeObject::node_message;
    }
    fail(pos, "expected an attribute object kind, found '" + std::string(kind) + "'");
  }

  // INT min max | HEX min max | FLOAT min max | STRING | ENUM "a", "b", ...
  void parse_attribute_type(AttributeDefinition& def) {
    const SourcePos pos = next_pos();
    const std::string_view type = read_identifier("the attribute type (INT, HEX, FLOAT, STRING, ENUM)");
    if (type == "INT" || type == "HEX" || type == "FLOAT") {
      def.type = type == "INT" ? AttributeType::integer : type == "HEX" ? AttributeType::hex : AttributeType::floating;
      skip_space();
      if (peek() == ';') return;  // some writers leave the range out
      def.minimum = read_double("the minimum of attribute '" + def.name + "'");
      def.maximum = read_double("the maximum of attribute '" + def.name + "'");
    } else if (type == "STRING") {
      def.type = AttributeType::string;
    } else if (type == "ENUM") {
      def.type = AttributeType::enumeration;
      for (skip_space(); peek() == '"'; skip_space()) {
        def.enum_values.push_back(read_string("an ENUM value"));
        if (!try_char(',')) break;
      }
    } else {
      fail(pos, "expected an attribute type (INT, HEX, FLOAT, STRING, ENUM), found '" + std::string(type) + "'");
    }
  }

  // BA_DEF_DEF_ "name" value ;   BA_DEF_DEF_REL_ "name" value ;
  void parse_attribute_default() {
    const SourcePos pos = here();
    const std::string keyword(read_identifier("BA_DEF_DEF_"));
    const std::string name = read_string("the attribute name in " + keyword);
    AttributeValue value = read_attribute_value(name);
    expect_char(';', "at the end of " + keyword);
    for (auto& def : db_.attribute_definitions) {
      if (def.name == name) {
        def.default_value = std::move(value);
        return;
      }
    }
    warn(pos, keyword + " for undefined attribute '" + name + "'");
  }

  // BA_ "name" [BU_ node | BO_ id | SG_ id signal | EV_ name] value ;
  void parse_attribute() {
    const SourcePos pos = read_keyword("BA_");
    Attribute attribute;
    attribute.pos = pos;
    attribute.name = read_string("the attribute name after BA_");
    skip_space();
    std::vector<Attribute>* target = &db_.attributes;
    if (peek() != '"' && !is_number_start(peek())) {
      const SourcePos object_pos = here();
      target = attribute_target(read_identifier("BU_, BO_, SG_, EV_ or a value"), pos, object_pos);
    }
    attribute.value = read_attribute_value(attribute.name);
    expect_char(';', "at the end of BA_");
    if (db_.find_attribute_definition(attribute.name) == nullptr) {
      warn(pos, "BA_ sets undefined attribute '" + attribute.name + "'");
    }
    if (target != nullptr) target->push_back(std::move(attribute));
  }

  std::vector<Attribute>* attribute_target(std::string_view object, SourcePos pos, SourcePos object_pos) {
    if (object == "BU_") {
      const std::string_view name = read_identifier("the node name after BU_");
      Node* node = find_node(name);
      if (node == nullptr) warn(pos, "BA_ names unknown node '" + std::string(name) + "'");
      return node == nullptr ? nullptr : &node->attributes;
    }
    if (object == "BO_") {
      Message* message = message_for(read_u32("the message id after BO_"), pos, "BA_");
      return message == nullptr ? nullptr : &message->attributes;
    }
    if (object == "SG_") {
      Signal* signal = read_signal_reference(pos, "BA_");
      return signal == nullptr ? nullptr : &signal->attributes;
    }
    if (object == "EV_") {
      const std::string_view name = read_identifier("the environment variable after EV_");
      EnvironmentVariable* ev = find_env_var(name);
      if (ev == nullptr) warn(pos, "BA_ names unknown environment variable '" + std::string(name) + "'");
      return ev == nullptr ? nullptr : &ev->attributes;
    }
    fail(object_pos, "expected BU_, BO_, SG_ or EV_ after the attribute name, found '" + std::string(object) + "'");
  }

  // BA_REL_ "name" BU_SG_REL_ node SG_ id signal value ;  (or BU_EV_REL_ node env / BU_BO_REL_ node id)
  void parse_relation_attribute() {
    const SourcePos pos = read_keyword("BA_REL_");
    RelationAttribute rel;
    rel.pos = pos;
    rel.name = read_string("the attribute name after BA_REL_");
    rel.object = read_object_kind(true);
    rel.node = std::string(read_identifier("the node name in BA_REL_"));
    if (rel.object == AttributeObject::node_signal) {
      read_keyword("SG_");
      rel.message_dbc_id = read_u32("the message id in BA_REL_");
      rel.signal = std::string(read_identifier("the signal name in BA_REL_"));
    } else if (rel.object == AttributeObject::node_message) {
      rel.message_dbc_id = read_u32("the message id in BA_REL_");
    } else {
      rel.env_var = std::string(read_identifier("the environment variable in BA_REL_"));
    }
    rel.value = read_attribute_value(rel.name);
    expect_char(';', "at the end of BA_REL_");
    db_.relation_attributes.push_back(std::move(rel));
  }

  // VAL_ id signal { value "label" } ;   VAL_ env_var { value "label" } ;
  void parse_value_description() {
    const SourcePos pos = read_keyword("VAL_");
    skip_space();
    ValueLabels* target = nullptr;
    if (is_digit(peek())) {
      Signal* signal = read_signal_reference(pos, "VAL_");
      if (signal != nullptr) target = &signal->value_labels;
    } else {
      const std::string_view name = read_identifier("a message id or environment variable after VAL_");
      EnvironmentVariable* ev = find_env_var(name);
      if (ev == nullptr) warn(pos, "VAL_ names unknown environment variable '" + std::string(name) + "'");
      if (ev != nullptr) target = &ev->value_labels;
    }
    ValueLabels labels = read_value_labels("VAL_");
    if (target != nullptr) *target = std::move(labels);
  }

  // SIG_VALTYPE_ id signal : 0|1|2 ;
  void parse_signal_value_type() {
    const SourcePos pos = read_keyword("SIG_VALTYPE_");
    Signal* signal = read_signal_reference(pos, "SIG_VALTYPE_");
    try_char(':');
    const SourcePos type_pos = next_pos();
    const std::uint32_t type = read_u32("the value type (0 integer, 1 float, 2 double)");
    expect_char(';', "at the end of SIG_VALTYPE_");
    if (type > 2) fail(type_pos, "expected value type 0, 1 or 2 in SIG_VALTYPE_, found " + std::to_string(type));
    if (signal == nullptr) return;
    const std::uint32_t needed = type == 1 ? 32 : 64;
    if (type != 0 && signal->length != needed) {
      warn(pos, "signal '" + signal->name + "' is " + std::to_string(signal->length) + " bits but SIG_VALTYPE_ " +
                    std::to_string(type) + " needs " + std::to_string(needed) + "; kept as an integer");
      return;
    }
    signal->value_type = type == 0 ? ValueType::integer : type == 1 ? ValueType::float32 : ValueType::float64;
  }

  // SIG_GROUP_ id name repetitions : signal signal ... ;
  void parse_signal_group() {
    const SourcePos pos = read_keyword("SIG_GROUP_");
    const std::uint32_t id = read_u32("the message id after SIG_GROUP_");
    SignalGroup group;
    group.pos = pos;
    group.name = std::string(read_identifier("the signal group name"));
    group.repetitions = read_u32("the repetition count of SIG_GROUP_");
    expect_char(':', "after the repetition count of SIG_GROUP_");
    group.signals = read_name_list();
    expect_char(';', "at the end of SIG_GROUP_");
    Message* message = message_for(id, pos, "SIG_GROUP_");
    if (message == nullptr) return;
    for (const auto& name : group.signals) {
      if (signal_in(*message, name) == no_signal) {
        warn(pos, "SIG_GROUP_ '" + group.name + "' names unknown signal '" + name + "'");
      }
    }
    message->signal_groups.push_back(std::move(group));
  }

  // SG_MUL_VAL_ id signal multiplexor low-high, low-high ;
  void parse_multiplexed_values() {
    const SourcePos pos = read_keyword("SG_MUL_VAL_");
    const std::uint32_t id = read_u32("the message id after SG_MUL_VAL_");
    const std::string signal_name(read_identifier("the multiplexed signal name in SG_MUL_VAL_"));
    const std::string mux_name(read_identifier("the multiplexor name in SG_MUL_VAL_"));
    std::vector<MuxRange> ranges;
    do {
      MuxRange range;
      range.low = read_u64("the low end of a multiplexor range (low-high)");
      expect_char('-', "between the ends of a multiplexor range");
      range.high = read_u64("the high end of a multiplexor range (low-high)");
      if (range.low > range.high) {
        warn(pos, "multiplexor range " + std::to_string(range.low) + "-" + std::to_string(range.high) +
                      " is reversed; read as " + std::to_string(range.high) + "-" + std::to_string(range.low));
        std::swap(range.low, range.high);
      }
      ranges.push_back(range);
    } while (try_char(','));
    expect_char(';', "at the end of SG_MUL_VAL_");
    Message* message = message_for(id, pos, "SG_MUL_VAL_");
    if (message == nullptr) return;
    const std::int32_t signal = signal_in(*message, signal_name);
    const std::int32_t mux = signal_in(*message, mux_name);
    if (signal == no_signal || mux == no_signal) {
      warn(pos, "SG_MUL_VAL_ names unknown signal '" + (signal == no_signal ? signal_name : mux_name) +
                    "' in message '" + message->name + "'");
      return;
    }
    Signal& s = message->signals[static_cast<std::size_t>(signal)];
    if (!s.is_multiplexed) {
      warn(pos, "SG_MUL_VAL_ for signal '" + s.name + "', which is not marked mN; now multiplexed");
      s.is_multiplexed = true;
    }
    s.multiplexor = mux;
    s.mux_ranges = std::move(ranges);
  }

  // Sections we do not model (SGTYPE_, CAT_, FILTER, EV_DATA_, ...) and unknown words: skipped to
  // their ';', or to the next line that starts with a keyword when the ';' is missing.
  void skip_unknown_section(SourcePos pos, std::string_view word) {
    warn(pos, (is_keyword(word) ? "section '" : "unknown section '") + std::string(word) + "' skipped");
    advance(word.size());
    bool in_string = false;
    while (!at_end()) {
      const char c = peek();
      if (c == '"') in_string = !in_string;
      if (c == '\\' && in_string && pos_ + 1 < text_.size()) advance(1);
      if (!in_string && c == ';') {
        advance(1);
        return;
      }
      advance(1);
      if (c == '\n' && !in_string && line_starts_with_keyword()) return;
    }
  }

  bool line_starts_with_keyword() const {
    std::size_t i = pos_;
    while (i < text_.size() && (text_[i] == ' ' || text_[i] == '\t')) ++i;
    std::size_t end = i;
    while (end < text_.size() && is_ident_char(text_[end])) ++end;
    return end > i && is_keyword(text_.substr(i, end - i));
  }

  // ---- shared pieces ----------------------------------------------------------------------
  // { value "label" } ;
  ValueLabels read_value_labels(std::string_view where) {
    ValueLabels labels;
    for (skip_space(); peek() != ';'; skip_space()) {
      if (at_end()) fail(here(), "expected ';' at the end of " + std::string(where) + ", found end of file");
      ValueLabel entry;
      entry.value = read_label_key(where);
      entry.label = read_string("the label string after value " + std::to_string(entry.value));
      labels.push_back(std::move(entry));
    }
    advance(1);
    return labels;
  }

  // Keys are raw values; an unsigned 64-bit key above INT64_MAX keeps its bit pattern.
  std::int64_t read_label_key(std::string_view where) {
    const SourcePos pos = next_pos();
    const Number n = read_number("a value (integer) or ';' in " + std::string(where));
    if (!n.integral || !n.fits) {
      if (std::floor(n.value) == n.value && std::fabs(n.value) < 9.2e18) return static_cast<std::int64_t>(n.value);
      fail(pos, "expected an integer value in " + std::string(where) + ", found " + std::to_string(n.value));
    }
    if (n.negative) {
      if (n.magnitude > (std::uint64_t{1} << 63U)) fail(pos, "value in " + std::string(where) + " is below INT64_MIN");
      return static_cast<std::int64_t>(~n.magnitude + 1);
    }
    return static_cast<std::int64_t>(n.magnitude);
  }

  // Signal reference "id name" (CM_ SG_, BA_ SG_, VAL_, SIG_VALTYPE_): nullptr with a warning
  // when the message or signal does not exist.
  Signal* read_signal_reference(SourcePos pos, std::string_view where) {
    const std::uint32_t id = read_u32("the message id in " + std::string(where));
    const std::string_view name = read_identifier("the signal name in " + std::string(where));
    Message* message = message_for(id, pos, where);
    if (message == nullptr) return nullptr;
    const std::int32_t index = signal_in(*message, name);
    if (index == no_signal) {
      warn(pos,
           std::string(where) + " names unknown signal '" + std::string(name) + "' in message '" + message->name + "'");
      return nullptr;
    }
    return &message->signals[static_cast<std::size_t>(index)];
  }

  Message* message_for(std::uint32_t dbc_id, SourcePos pos, std::string_view where) {
    const auto it = message_index_.find(dbc_id);
    if (it == message_index_.end()) {
      warn(pos, std::string(where) + " names unknown message id " + std::to_string(dbc_id));
      return nullptr;
    }
    return &db_.messages[it->second];
  }

  // Name lookups go through hash maps: a generated file may hold tens of thousands of names.
  std::int32_t signal_in(const Message& message, std::string_view name) const {
    const auto& names = signal_names_[static_cast<std::size_t>(&message - db_.messages.data())];
    const auto it = names.find(std::string(name));
    return it == names.end() ? no_signal : it->second;
  }

  Node* find_node(std::string_view name) {
    const auto it = node_index_.find(std::string(name));
    return it == node_index_.end() ? nullptr : &db_.nodes[it->second];
  }

  EnvironmentVariable* find_env_var(std::string_view name) {
    const auto it = env_index_.find(std::string(name));
    return it == env_index_.end() ? nullptr : &db_.environment_variables[it->second];
  }

  // Names separated by spaces or commas, ending at the first keyword or non-name.
  std::vector<std::string> read_name_list() {
    std::vector<std::string> names;
    for (;;) {
      skip_space();
      const std::string_view word = peek_identifier();
      if (word.empty() || is_keyword(word)) break;
      advance(word.size());
      if (word != "Vector__XXX") names.emplace_back(word);
      skip_space();
      if (peek() == ',') advance(1);
    }
    return names;
  }

  AttributeValue read_attribute_value(const std::string& name) {
    skip_space();
    if (peek() == '"') return read_string("the value of attribute '" + name + "'");
    const Number n = read_number("the value of attribute '" + name + "' (number or string)");
    if (n.integral && n.fits && (n.negative ? n.magnitude <= (std::uint64_t{1} << 63U) : n.magnitude <= INT64_MAX)) {
      return n.negative ? static_cast<std::int64_t>(~n.magnitude + 1) : static_cast<std::int64_t>(n.magnitude);
    }
    return n.value;
  }

  // ---- lexing -----------------------------------------------------------------------------
  [[nodiscard]] bool at_end() const { return pos_ >= text_.size(); }
  [[nodiscard]] char peek() const { return at_end() ? '\0' : text_[pos_]; }

  void advance(std::size_t n) {
    for (std::size_t i = 0; i < n && pos_ < text_.size(); ++i) {
      if (text_[pos_] == '\n') {
        ++line_;
        line_start_ = pos_ + 1;
      }
      ++pos_;
    }
  }

  void skip_space() {
    while (!at_end()) {
      const char c = peek();
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
        advance(1);
      } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '/') {
        while (!at_end() && peek() != '\n') advance(1);
      } else {
        break;
      }
    }
  }

  // Position of the cursor; columns count characters, not bytes.
  [[nodiscard]] SourcePos here() const {
    std::uint32_t column = 1;
    for (std::size_t i = line_start_; i < pos_ && i < text_.size(); ++i) {
      if ((static_cast<unsigned char>(text_[i]) & 0xC0U) != 0x80U) ++column;
    }
    return SourcePos{line_, column};
  }

  // C identifiers, plus names that start with digits (opendbc's psa file has "0_COUNTER"); a
  // run of digits alone is a number, not a name.
  SourcePos next_pos() {
    skip_space();
    return here();
  }

  std::string_view peek_identifier() const {
    std::size_t end = pos_;
    bool has_non_digit = false;
    while (end < text_.size() && is_ident_char(text_[end])) {
      has_non_digit = has_non_digit || !is_digit(text_[end]);
      ++end;
    }
    if (!has_non_digit) return {};
    return text_.substr(pos_, end - pos_);
  }

  std::string_view read_identifier(std::string_view what) {
    skip_space();
    const std::string_view word = peek_identifier();
    if (word.empty()) fail(here(), "expected " + std::string(what) + ", found " + describe_next());
    advance(word.size());
    return word;
  }

  SourcePos read_keyword(std::string_view keyword) {
    skip_space();
    const SourcePos pos = here();
    if (peek_identifier() != keyword) fail(pos, "expected " + std::string(keyword) + ", found " + describe_next());
    advance(keyword.size());
    return pos;
  }

  void expect_char(char c, std::string_view context) {
    skip_space();
    if (peek() != c || at_end()) {
      fail(here(), "expected '" + std::string(1, c) + "' " + std::string(context) + ", found " + describe_next());
    }
    advance(1);
  }

  bool try_char(char c) {
    skip_space();
    if (at_end() || peek() != c) return false;
    advance(1);
    return true;
  }

  char read_char(std::string_view what, std::string_view allowed) {
    skip_space();
    const char c = peek();
    if (at_end() || allowed.find(c) == std::string_view::npos) {
      fail(here(), "expected " + std::string(what) + ", found " + describe_next());
    }
    advance(1);
    return c;
  }

  // "text" with \" and \\ escapes; may span lines.
  std::string read_string(const std::string& what) {
    skip_space();
    const SourcePos start = here();
    if (peek() != '"') fail(start, "expected " + what + " (a quoted string), found " + describe_next());
    advance(1);
    std::string out;
    for (;;) {
      if (at_end()) fail(start, "unterminated string (" + what + "): no closing '\"' before end of file");
      const char c = peek();
      if (c == '"') break;
      if (c == '\\' && pos_ + 1 < text_.size() && (text_[pos_ + 1] == '"' || text_[pos_ + 1] == '\\')) {
        out.push_back(text_[pos_ + 1]);
        advance(2);
        continue;
      }
      if (c != '\r') out.push_back(c);  // CRLF inside a multi-line comment becomes LF
      advance(1);
    }
    advance(1);
    return out;
  }

  static bool is_number_start(char c) { return is_digit(c) || c == '-' || c == '+' || c == '.'; }

  Number read_number(const std::string& what) {
    skip_space();
    const SourcePos pos = here();
    std::size_t i = pos_;
    Number n;
    if (i < text_.size() && (text_[i] == '+' || text_[i] == '-')) {
      n.negative = text_[i] == '-';
      ++i;
    }
    const std::size_t digits_begin = i;
    while (i < text_.size() && is_digit(text_[i])) ++i;
    const std::size_t int_end = i;
    n.integral = true;
    if (i < text_.size() && text_[i] == '.') {
      n.integral = false;
      ++i;
      while (i < text_.size() && is_digit(text_[i])) ++i;
    }
    const bool has_digits = int_end > digits_begin || i > int_end + 1;
    if (!has_digits) fail(pos, "expected " + what + ", found " + describe_next());
    if (i < text_.size() && (text_[i] == 'e' || text_[i] == 'E')) {
      std::size_t j = i + 1;
      if (j < text_.size() && (text_[j] == '+' || text_[j] == '-')) ++j;
      if (j < text_.size() && is_digit(text_[j])) {
        n.integral = false;
        while (j < text_.size() && is_digit(text_[j])) ++j;
        i = j;
      }
    }
    const char* begin = text_.data() + digits_begin;
    const char* end = text_.data() + i;
    if (n.integral) {
      n.fits = std::from_chars(begin, end, n.magnitude).ec == std::errc{};
    }
    double magnitude = 0;
    const auto result = std::from_chars(begin, end, magnitude);
    if (result.ec == std::errc::result_out_of_range) {
      magnitude = std::numeric_limits<double>::infinity();
    } else if (result.ec != std::errc{} || result.ptr != end) {
      fail(pos, "expected " + what + ", found " + describe_next());
    }
    n.value = n.negative ? -magnitude : magnitude;
    advance(i - pos_);
    if (!std::isfinite(n.value)) fail(pos, "number out of range for " + what);
    return n;
  }

  double read_double(const std::string& what) { return read_number(what).value; }

  std::uint64_t read_u64(const std::string& what) {
    skip_space();
    const SourcePos pos = here();
    if (!is_digit(peek())) fail(pos, "expected " + what + " (an unsigned integer), found " + describe_next());
    std::size_t end = pos_;
    while (end < text_.size() && is_digit(text_[end])) ++end;
    std::uint64_t value = 0;
    const auto result = std::from_chars(text_.data() + pos_, text_.data() + end, value);
    if (result.ec != std::errc{}) fail(pos, what + " is too large");
    advance(end - pos_);
    return value;
  }

  std::uint32_t read_u32(const std::string& what) {
    const SourcePos pos = next_pos();
    const std::uint64_t value = read_u64(what);
    if (value > std::numeric_limits<std::uint32_t>::max())
      fail(pos, what + " is too large (" + std::to_string(value) + ")");
    return static_cast<std::uint32_t>(value);
  }

  // The next token as an error message shows it.
  [[nodiscard]] std::string describe_next() const {
    if (at_end()) return "end of file";
    const char c = peek();
    if (c == '\n' || c == '\r') return "end of line";
    std::size_t end = pos_;
    if (is_ident_char(c)) {
      while (end < text_.size() && is_ident_char(text_[end]) && end - pos_ < 40) ++end;
    } else if (c == '"') {
      end = pos_ + 1;
      while (end < text_.size() && text_[end] != '"' && text_[end] != '\n' && end - pos_ < 40) ++end;
      if (end < text_.size() && text_[end] == '"') ++end;
    } else {
      end = pos_ + 1;
      while (end < text_.size() && (static_cast<unsigned char>(text_[end]) & 0xC0U) == 0x80U) ++end;
    }
    return "'" + std::string(text_.substr(pos_, end - pos_)) + "'";
  }

  void warn(SourcePos pos, std::string message) const { sink_.warn(pos, std::move(message)); }
  [[noreturn]] static void fail(SourcePos pos, std::string message) { throw ParseError{pos, std::move(message)}; }

  std::string_view text_;
  const DiagnosticSink& sink_;
  std::size_t pos_ = 0;
  std::uint32_t line_ = 1;
  std::size_t line_start_ = 0;
  Database db_;
  std::unordered_map<std::uint32_t, std::size_t> message_index_;
  std::vector<std::unordered_map<std::string, std::int32_t>> signal_names_;  // per message: short name → index
  std::unordered_map<std::string, std::size_t> node_index_;
  std::unordered_map<std::string, std::size_t> env_index_;
};

}  // namespace

DbcParseResult parse_dbc_string(std::string_view bytes, std::string_view file_name) {
  DbcParseResult result;
  const DiagnosticSink sink{std::string(file_name), &result.diagnostics};
  bool converted = false;
  const std::string text = dbc_text_to_utf8(bytes, converted);
  if (converted) sink.warn(SourcePos{}, "file is not valid UTF-8; read as CP1252 (Latin-1) and converted");
  try {
    Parser parser(text, sink);
    Database db = parser.parse_database();
    db.converted_from_cp1252 = converted;
    detail::resolve_database(db, sink);
    result.database = std::move(db);
  } catch (const ParseError& e) {
    sink.add(Severity::error, e.pos, e.message);
  }
  return result;
}

DbcParseResult parse_dbc_file(const std::string& path) {
  const config::FileText file = config::read_file(path);
  if (!file.ok()) {
    DbcParseResult result;
    result.diagnostics.push_back(DbcDiagnostic{Severity::error, path, 0, 0, file.error});
    return result;
  }
  return parse_dbc_string(file.text, path);
}

}  // namespace dl::can

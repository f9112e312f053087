// dbc.hpp — the DBC database model and its parser.
//
// Design note. A DBC file is parsed into plain structs (Database → Message → Signal) that keep
// everything a tool may need later: value tables, comments, attributes with their definitions,
// multiplexing (simple `M`/`mN`, nested `mNM` and SG_MUL_VAL_ value ranges), signal groups,
// environment variables and source positions. The parser follows dbcppp's shape: one named
// function per grammar construct, positions kept for every message, and the parse succeeds
// only when the whole file is consumed. It never prints: errors and warnings come back as data
// (DbcDiagnostic, "file:line:column: message").
//
// The dialect is the one real files use, defects included. Things CANdb++ or opendbc write that
// are not strictly valid (a lowercase `m` multiplexor, signals past the DLC, overlapping signals
// without a multiplexer, messages without signals, sections we do not model) are warnings, not
// errors. Text is normalised to UTF-8: a file that is not valid UTF-8 is read as CP1252 (a
// superset of Latin-1's printable range), so names and comments can go straight into JSON.
//
// After parsing, references are resolved: every multiplexed signal names its multiplexor by index
// and lists the multiplexor values (ranges) that make it present; `System*LongSymbol` attributes
// have replaced the 32-character short names (the short name is kept in `short_name`).
// Frame ids are stored on-wire (`id` without the DBC's bit 31) with `extended` beside them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace dl::can {

enum class Severity : std::uint8_t { warning, error };

struct DbcDiagnostic {
  Severity severity = Severity::error;
  std::string file;
  std::uint32_t line = 0;    // 1-based; 0 when the diagnostic concerns the whole file
  std::uint32_t column = 0;  // 1-based, in characters
  std::string message;
  [[nodiscard]] std::string to_string() const;  // "file:line:column: error: message"
};

struct SourcePos {
  std::uint32_t line = 0;
  std::uint32_t column = 0;
};

enum class ByteOrder : std::uint8_t {
  little_endian,  // Intel, `@1`: start bit is the LSB
  big_endian,     // Motorola, `@0`: start bit is the MSB in Vector's sawtooth numbering
};

enum class ValueType : std::uint8_t { integer, float32, float64 };  // SIG_VALTYPE_ 0/1/2

struct ValueLabel {
  std::int64_t value = 0;  // the raw value (VAL_ keys may be negative)
  std::string label;
};
using ValueLabels = std::vector<ValueLabel>;

struct ValueTable {  // VAL_TABLE_
  std::string name;
  ValueLabels labels;
  SourcePos pos;
};

// Attribute values: INT/HEX and ENUM indices are integers, FLOAT is a double, STRING (and an
// enum default written as its label) is a string.
using AttributeValue = std::variant<std::int64_t, double, std::string>;

enum class AttributeObject : std::uint8_t {
  network,
  node,          // BU_
  message,       // BO_
  signal,        // SG_
  env_var,       // EV_
  node_signal,   // BU_SG_REL_
  node_env_var,  // BU_EV_REL_
  node_message,  // BU_BO_REL_
  signal_type,   // BA_DEF_SGTYPE_
};

enum class AttributeType : std::uint8_t { integer, hex, floating, string, enumeration };

struct AttributeDefinition {
  std::string name;
  AttributeObject object = AttributeObject::network;
  AttributeType type = AttributeType::integer;
  double minimum = 0;
  double maximum = 0;
  std::vector<std::string> enum_values;
  std::optional<AttributeValue> default_value;  // BA_DEF_DEF_ / BA_DEF_DEF_REL_
  SourcePos pos;
};

struct Attribute {  // BA_ on one object
  std::string name;
  AttributeValue value;
  SourcePos pos;
};

struct RelationAttribute {  // BA_REL_
  std::string name;
  AttributeObject object = AttributeObject::node_signal;
  std::string node;
  std::uint32_t message_dbc_id = 0;  // BU_SG_REL_ and BU_BO_REL_
  std::string signal;                // BU_SG_REL_
  std::string env_var;               // BU_EV_REL_
  AttributeValue value;
  SourcePos pos;
};

struct MuxRange {
  std::uint64_t low = 0;
  std::uint64_t high = 0;
};

inline constexpr std::int32_t no_signal = -1;

struct Signal {
  std::string name;        // long name when SystemSignalLongSymbol gives one
  std::string short_name;  // as written on the SG_ line
  std::uint32_t start_bit = 0;
  std::uint32_t length = 0;  // 1..64
  ByteOrder byte_order = ByteOrder::little_endian;
  bool is_signed = false;
  ValueType value_type = ValueType::integer;
  double factor = 1;
  double offset = 0;
  double minimum = 0;
  double maximum = 0;
  std::string unit;
  std::vector<std::string> receivers;
  // Multiplexing. A multiplexor (`M`, or `mNM` when it is itself multiplexed) selects which
  // multiplexed signals are present; a multiplexed signal (`mN`, `mNM`) is present when its
  // multiplexor is present and the multiplexor's raw value lies in one of `mux_ranges`.
  bool is_multiplexor = false;
  bool is_multiplexed = false;
  std::int32_t multiplexor = no_signal;  // index into Message::signals
  std::vector<MuxRange> mux_ranges;      // from `mN`, replaced by SG_MUL_VAL_ when given
  ValueLabels value_labels;
  std::string comment;
  std::vector<Attribute> attributes;
  SourcePos pos;

  // True when [minimum, maximum] constrains encoding ([0|0] in a DBC means "no range").
  [[nodiscard]] bool has_range() const noexcept { return minimum < maximum; }
  [[nodiscard]] const std::string* label_for(std::int64_t raw) const noexcept;
};

struct SignalGroup {  // SIG_GROUP_
  std::string name;
  std::uint32_t repetitions = 0;
  std::vector<std::string> signals;  // signal names (long names after resolution)
  SourcePos pos;
};

struct Message {
  std::string name;          // long name when SystemMessageLongSymbol gives one
  std::string short_name;    // as written on the BO_ line
  std::uint32_t dbc_id = 0;  // as written in the file (bit 31 = extended)
  std::uint32_t id = 0;      // on-wire identifier
  bool extended = false;
  std::uint32_t length = 0;               // bytes, from the BO_ line
  bool is_fd = false;                     // VFrameFormat says CAN FD, or the length needs FD
  std::uint32_t cycle_time_ms = 0;        // GenMsgCycleTime (message or default); 0 = not cyclic/unknown
  bool is_pseudo = false;                 // VECTOR__INDEPENDENT_SIG_MSG: holds unassigned signals, never decoded
  bool invalid_id = false;                // the id does not fit in 29 bits: never on the bus, never decoded
  std::string transmitter;                // "" for Vector__XXX
  std::vector<std::string> transmitters;  // BO_TX_BU_
  std::vector<Signal> signals;
  std::vector<SignalGroup> signal_groups;
  std::string comment;
  std::vector<Attribute> attributes;
  SourcePos pos;

  [[nodiscard]] bool is_multiplexed() const noexcept;
  [[nodiscard]] const Signal* find_signal(std::string_view name) const noexcept;  // long or short
  [[nodiscard]] std::int32_t signal_index(std::string_view name) const noexcept;  // or no_signal
};

struct Node {
  std::string name;  // long name when SystemNodeLongSymbol gives one
  std::string short_name;
  std::string comment;
  std::vector<Attribute> attributes;
  SourcePos pos;
};

struct EnvironmentVariable {  // EV_ (+ ENVVAR_DATA_)
  std::string name;
  std::string short_name;
  std::uint32_t type = 0;  // 0 integer, 1 float, 2 string
  double minimum = 0;
  double maximum = 0;
  std::string unit;
  double initial_value = 0;
  std::uint32_t ev_id = 0;
  std::string access_type;  // DUMMY_NODE_VECTOR0..3 / 8000..8003
  std::vector<std::string> access_nodes;
  std::optional<std::uint32_t> data_size;  // ENVVAR_DATA_
  ValueLabels value_labels;
  std::string comment;
  std::vector<Attribute> attributes;
  SourcePos pos;
};

struct Database {
  std::string file;                      // name given to the parser, used in diagnostics
  std::string version;                   // VERSION
  std::vector<std::string> new_symbols;  // NS_
  std::uint32_t baudrate = 0;            // BS_ (rarely given)
  std::uint32_t btr1 = 0;
  std::uint32_t btr2 = 0;
  std::vector<Node> nodes;
  std::vector<ValueTable> value_tables;
  std::vector<Message> messages;
  std::vector<EnvironmentVariable> environment_variables;
  std::vector<AttributeDefinition> attribute_definitions;
  std::vector<Attribute> attributes;  // network attributes
  std::vector<RelationAttribute> relation_attributes;
  std::string comment;                 // network comment
  bool converted_from_cp1252 = false;  // the file was not UTF-8 and was read as CP1252

  [[nodiscard]] const Message* find_message(std::uint32_t id, bool extended) const noexcept;
  [[nodiscard]] const Message* find_message(std::string_view name) const noexcept;
  [[nodiscard]] const AttributeDefinition* find_attribute_definition(std::string_view name) const noexcept;
  [[nodiscard]] std::size_t signal_count() const noexcept;  // all signals, pseudo-message excluded
};

// One past the last byte the signal's bits touch: a frame needs that many bytes to carry it.
// Past 64 bytes (no CAN frame carries it) gives max_signal_end_byte + 1.
inline constexpr std::uint32_t max_signal_end_byte = 64;
[[nodiscard]] std::uint32_t signal_end_byte(const Signal& signal);

// Value of attribute `name` on an object, else the definition's default, else nullptr.
[[nodiscard]] const AttributeValue* find_attribute(const Database& db, const std::vector<Attribute>& on_object,
                                                   std::string_view name) noexcept;

struct DbcParseResult {
  std::optional<Database> database;  // set when the parse succeeded
  std::vector<DbcDiagnostic> diagnostics;
  [[nodiscard]] bool ok() const noexcept { return database.has_value(); }
  [[nodiscard]] std::size_t warning_count() const noexcept;
  [[nodiscard]] std::size_t error_count() const noexcept;
};

// Parses DBC text; `file_name` is used in diagnostics only.
[[nodiscard]] DbcParseResult parse_dbc_string(std::string_view text, std::string_view file_name);
// Reads and parses a file; an unreadable file is an error diagnostic (line 0) naming the errno text.
[[nodiscard]] DbcParseResult parse_dbc_file(const std::string& path);

// Converts text to UTF-8: valid UTF-8 is returned as is (a BOM is dropped), anything else is
// read as CP1252. `converted` tells which happened.
[[nodiscard]] std::string dbc_text_to_utf8(std::string_view bytes, bool& converted);

inline constexpr std::string_view independent_signals_message = "VECTOR__INDEPENDENT_SIG_MSG";

}  // namespace dl::can

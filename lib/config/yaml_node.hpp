// yaml_node.hpp — the YAML helpers every configuration loader shares.
//
// Design note. Problems name the place in the file as "file:line" (1-based, from the node's
// mark), and a number is accepted only when the whole scalar is one finite decimal number
// (yaml-cpp's as<double>() takes ".inf" and stops at trailing text, which a loader must reject).
//
// Keys. yaml-cpp keeps every pair of a mapping and a lookup returns the first, so a repeated
// key would silently lose its second value; and a key that is a sequence, a mapping or empty
// cannot be read as a name (as<std::string>() throws). Every loader calls
// require_plain_unique_keys() on the parsed document before reading it: it walks the whole tree
// (block and flow mappings, sequences, any depth) and reports, in document order,
//   "file:LINE: duplicate key 'detector.pedal_on_pct' (first at line FIRST)"
//   "file:LINE: engine.max_torque: a key must be a plain name, not a sequence"
// with key paths from the root (sequence items as [0-based index], "<top>" for the root). Keys
// compare by their scalar text, as lookups do. Past 100 problems the rest are counted. A node
// reached again through an alias is walked once, so cycles (`&a [*a]`) and alias bombs cost no
// more than the text that wrote them.
#pragma once

#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace dl::config {

// "origin:line" of `node`.
[[nodiscard]] std::string where(const std::string& origin, const YAML::Node& node);

// True and `out` set when `node` is a scalar holding exactly one finite number.
[[nodiscard]] bool parse_number(const YAML::Node& node, double& out);

// Every repeated or non-plain mapping key under `root`, as the note above words it.
[[nodiscard]] std::vector<std::string> key_problems(const YAML::Node& root, const std::string& origin);

// Throws ConfigError listing key_problems(root, origin) when there is any.
void require_plain_unique_keys(const YAML::Node& root, const std::string& origin);

}  // namespace dl::config

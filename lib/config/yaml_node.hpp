// yaml_node.hpp — the YAML helpers every configuration loader shares.
//
// Design note. Problems name the place in the file as "file:line" (1-based, from the node's
// mark), and a number is accepted only when the whole scalar is one finite decimal number
// (yaml-cpp's as<double>() takes ".inf" and stops at trailing text, which a loader must reject).
#pragma once

#include <string>

namespace YAML {
class Node;
}

namespace dl::config {

// "origin:line" of `node`.
[[nodiscard]] std::string where(const std::string& origin, const YAML::Node& node);

// True and `out` set when `node` is a scalar holding exactly one finite number.
[[nodiscard]] bool parse_number(const YAML::Node& node, double& out);

}  // namespace dl::config

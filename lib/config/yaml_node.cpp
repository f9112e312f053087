#include "config/yaml_node.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <unordered_map>

#include "config/param_table.hpp"

namespace dl::config {

std::string where(const std::string& origin, const YAML::Node& node) {
  return origin + ":" + std::to_string(node.Mark().line + 1);
}

bool parse_number(const YAML::Node& node, double& out) {
  if (!node.IsScalar()) return false;
  const std::string& text = node.Scalar();
  const char* first = text.data();
  const char* last = first + text.size();
  if (first != last && *first == '+') ++first;
  const auto res = std::from_chars(first, last, out);
  return res.ec == std::errc{} && res.ptr == last && std::isfinite(out);
}

namespace {

// The containers already walked, bucketed by source position so identity (Node::is) is checked
// against the one or two nodes that start there (a block mapping and its flow-mapping first key).
class Visited {
 public:
  // False when `node` was seen before; else records it.
  bool insert(const YAML::Node& node) {
    auto& bucket = by_pos_[node.Mark().pos];
    for (const YAML::Node& n : bucket) {
      if (n.is(node)) return false;
    }
    bucket.push_back(node);
    return true;
  }

 private:
  std::unordered_map<int, std::vector<YAML::Node>> by_pos_;
};

// The walk keeps one segment per container ("engine", "[2]") and its parent, so a path is only
// spelled out for a key that is reported: deep nesting costs no path copies.
struct Segment {
  std::size_t parent = 0;
  std::string name;    // a mapping key, or "[i]"
  bool index = false;  // a sequence item: no dot before it
};

// No YAML::Node here: sorting would assign them, and assigning a Node rewrites the document.
struct Finding {
  const std::string* key = nullptr;  // the node's scalar (alive as long as the document); null: not a plain name
  const char* kind = "";             // what the key is instead, when not a plain name
  int pos = 0;
  int line = 0;
  int first_line = 0;   // of a repeated key
  std::size_t map = 0;  // segment of the mapping holding it
};

const char* kind_name(const YAML::Node& n) {
  if (n.IsMap()) return "a mapping";
  if (n.IsSequence()) return "a sequence";
  return "empty (null)";
}

struct Walk {
  std::vector<Segment> segments{{0, ""}};                 // [0] is the root
  std::vector<std::pair<YAML::Node, std::size_t>> stack;  // containers to visit, segment each
  std::vector<Finding> findings;
  Visited visited;

  // "a.b[2].c": the segments from the root to `segment`, then `key` (a mapping key; may be empty).
  std::string path(std::size_t segment, const std::string& key) const {
    std::vector<const Segment*> parts;
    for (std::size_t s = segment; s != 0; s = segments[s].parent) parts.push_back(&segments[s]);
    std::string out;
    for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
      if (it != parts.rbegin() && !(*it)->index) out += '.';
      out += (*it)->name;
    }
    if (!parts.empty() && !key.empty()) out += '.';
    return out + key;
  }

  // Queues `children` (in document order) to pop first to last. push_back only: YAML::Node's
  // assignment rebinds the node it refers to, which shuffling a vector of them would do.
  void queue(std::vector<std::pair<YAML::Node, std::string>>& children, std::size_t parent, bool index) {
    while (!children.empty()) {
      segments.push_back({parent, std::move(children.back().second), index});
      stack.emplace_back(children.back().first, segments.size() - 1);
      children.pop_back();
    }
  }

  void visit_map(const YAML::Node& map, std::size_t segment) {
    std::unordered_map<std::string, int> first_line;
    std::vector<std::pair<YAML::Node, std::string>> children;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Mark at = it->first.Mark();
      if (!it->first.IsScalar()) {
        findings.push_back({nullptr, kind_name(it->first), at.pos, at.line + 1, 0, segment});
        continue;
      }
      const auto [seen, fresh] = first_line.emplace(it->first.Scalar(), at.line + 1);
      if (!fresh) findings.push_back({&it->first.Scalar(), "", at.pos, at.line + 1, seen->second, segment});
      if (it->second.IsMap() || it->second.IsSequence()) children.emplace_back(it->second, it->first.Scalar());
    }
    queue(children, segment, false);
  }

  void visit_sequence(const YAML::Node& seq, std::size_t segment) {
    std::vector<std::pair<YAML::Node, std::string>> children;
    std::size_t i = 0;
    for (const YAML::Node& item : seq) {
      if (item.IsMap() || item.IsSequence()) children.emplace_back(item, "[" + std::to_string(i) + "]");
      ++i;
    }
    queue(children, segment, true);
  }
};

// Past this many, the rest are counted: a generated file can repeat a key thousands of times.
constexpr std::size_t max_listed = 100;

}  // namespace

std::vector<std::string> key_problems(const YAML::Node& root, const std::string& origin) {
  Walk w;
  if (root.IsMap() || root.IsSequence()) w.stack.emplace_back(root, 0);
  while (!w.stack.empty()) {
    const auto [node, segment] = std::move(w.stack.back());
    w.stack.pop_back();
    if (!w.visited.insert(node)) continue;
    if (node.IsMap()) {
      w.visit_map(node, segment);
    } else {
      w.visit_sequence(node, segment);
    }
  }
  auto& found = w.findings;
  std::stable_sort(found.begin(), found.end(), [](const Finding& a, const Finding& b) { return a.pos < b.pos; });
  std::vector<std::string> problems;
  for (std::size_t i = 0; i < found.size() && i < max_listed; ++i) {
    const Finding& r = found[i];
    if (r.key == nullptr) {
      const std::string map = w.path(r.map, "");
      problems.push_back(origin + ":" + std::to_string(r.line) + ": " + (map.empty() ? "<top>" : map) +
                         ": a key must be a plain name, not " + r.kind);
      continue;
    }
    problems.push_back(origin + ":" + std::to_string(r.line) + ": duplicate key '" + w.path(r.map, *r.key) +
                       "' (first at line " + std::to_string(r.first_line) + ")");
  }
  if (found.size() > max_listed) {
    problems.push_back(origin + ": " + std::to_string(found.size() - max_listed) + " more key problems not listed");
  }
  return problems;
}

void require_plain_unique_keys(const YAML::Node& root, const std::string& origin) {
  std::vector<std::string> problems = key_problems(root, origin);
  if (!problems.empty()) throw ConfigError(std::move(problems));
}

}  // namespace dl::config

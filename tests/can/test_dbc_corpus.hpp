// test_dbc_corpus.hpp — the shared DBC corpus, parsed once per test executable.
#pragma once

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "can/dbc.hpp"

namespace dl::can::test {

inline std::string corpus_dir() { return std::string(DRIVELINE_SHARED_DIR) + "/dbc-corpus"; }

// Every .dbc under dbc-corpus/, sorted, as paths relative to it ("opendbc/ESR.dbc").
inline std::vector<std::string> corpus_files() {
  std::vector<std::string> files;
  const std::filesystem::path root(corpus_dir());
  if (!std::filesystem::exists(root)) return files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(root)) {
    if (entry.is_regular_file() && entry.path().extension() == ".dbc") {
      files.push_back(std::filesystem::relative(entry.path(), root).generic_string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

inline const DbcParseResult& corpus_parse(const std::string& relative) {
  static std::map<std::string, DbcParseResult> cache;
  auto it = cache.find(relative);
  if (it == cache.end()) it = cache.emplace(relative, parse_dbc_file(corpus_dir() + "/" + relative)).first;
  return it->second;
}

inline const Database& corpus_db(const std::string& relative) {
  const DbcParseResult& r = corpus_parse(relative);
  if (!r.ok()) throw std::runtime_error("corpus file does not parse: " + relative);
  return *r.database;
}

}  // namespace dl::can::test

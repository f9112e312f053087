// run_tool.hpp — run the `driveline` binary as a person runs it, for the CLI tests: arguments,
// optional standard input from a shell command, exit code, standard output and error.
// Needs the driveline_cli (and, for the daemon's tests, drivelined) targets built into DRIVELINE_BIN_DIR.
#pragma once

#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace run_tool {

struct Run {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

// `text` with every `key` replaced by `value` (left to right, replacements not searched again).
inline std::string replace_all(std::string text, const std::string& key, const std::string& value) {
  for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size()))
    text.replace(at, key.size(), value);
  return text;
}

// A per-process path in the temporary directory (test executables may run in parallel).
inline std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("dl_test_" + std::to_string(::getpid()) + "_" + name)).string();
}

// Runs the program at `bin` with `args`; `input` (optional) is a shell command whose output
// becomes standard input.
inline Run tool_at(const std::string& bin, const std::string& args, const std::string& input = "") {
  INFO("no such program: " << bin);
  REQUIRE(std::filesystem::exists(bin));
  const std::string out = temp_path("run.out");
  const std::string err = temp_path("run.err");
  const std::string cmd = (input.empty() ? "" : input + " | ") + bin + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

// One of the project's binaries; a missing one is a failure that says what to build, not a skip.
inline Run tool(const std::string& name, const std::string& args, const std::string& input = "") {
  const std::string bin = std::string(DRIVELINE_BIN_DIR) + "/" + name;
  INFO("build the " << name << " target first: " << bin);
  REQUIRE(std::filesystem::exists(bin));
  return tool_at(bin, args, input);
}

inline Run driveline(const std::string& args, const std::string& input = "") { return tool("driveline", args, input); }
inline Run drivelined(const std::string& args, const std::string& input = "") {
  return tool("drivelined", args, input);
}

}  // namespace run_tool

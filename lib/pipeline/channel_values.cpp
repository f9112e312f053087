#include "pipeline/channel_values.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "config/gears.hpp"

namespace dl::pipeline {
namespace {

struct Label {
  std::string_view text;
  double code;
};

// The TCM's lock-up state; synonyms as DBC authors write them.
constexpr std::array<Label, 14> tcc_labels{{{"open", 0},
                                            {"unlocked", 0},
                                            {"disengaged", 0},
                                            {"released", 0},
                                            {"off", 0},
                                            {"slipping", 1},
                                            {"slip", 1},
                                            {"controlledslip", 1},
                                            {"partial", 1},
                                            {"locked", 2},
                                            {"lock", 2},
                                            {"lockup", 2},
                                            {"engaged", 2},
                                            {"closed", 2}}};
constexpr std::array<std::string_view, 3> tcc_names{"open", "slipping", "locked"};

// Neutral, park and reverse all say "no forward gear" to the pipeline.
constexpr std::array<Label, 7> gear_words{
    {{"neutral", 0}, {"n", 0}, {"park", 0}, {"p", 0}, {"reverse", 0}, {"r", 0}, {"none", 0}}};

std::string normalised(std::string_view label) {
  std::string s;
  for (const char ch : label) {
    if (std::isalnum(static_cast<unsigned char>(ch)) != 0)
      s += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  }
  return s;
}

// "3", "gear3", "3rd", "d3" -> 3 within 1..max_gears.
std::optional<double> gear_number(const std::string& s) {
  std::string digits;
  for (const char ch : s) {
    if (std::isdigit(static_cast<unsigned char>(ch)) != 0) digits += ch;
  }
  if (digits.empty() || digits.size() > 2) return std::nullopt;
  const int g = std::stoi(digits);
  if (g < 1 || g > config::max_gears) return std::nullopt;
  return static_cast<double>(g);
}

}  // namespace

bool is_enumerated(dsp::Channel c) noexcept { return c == dsp::Channel::tcc_locked || c == dsp::Channel::gear; }

std::optional<double> code_of(dsp::Channel c, std::string_view label) {
  const std::string s = normalised(label);
  if (c == dsp::Channel::tcc_locked) {
    for (const Label& l : tcc_labels) {
      if (l.text == s) return l.code;
    }
    // Longer labels ("Lock-up engaged", "TCC unlocked"): the word that decides, negations first.
    const auto has = [&](std::string_view w) { return s.find(w) != std::string::npos; };
    if (has("unlock") || has("open") || has("disengag") || has("releas")) return 0.0;
    if (has("slip")) return 1.0;
    if (has("lock") || has("engag") || has("closed")) return 2.0;
    return std::nullopt;
  }
  if (c == dsp::Channel::gear) {
    for (const Label& l : gear_words) {
      if (l.text == s) return l.code;
    }
    return gear_number(s);
  }
  return std::nullopt;
}

std::string vocabulary_text(dsp::Channel c) {
  if (c == dsp::Channel::tcc_locked) return "open (unlocked, disengaged), slipping (slip), locked (lock, engaged)";
  if (c == dsp::Channel::gear) return "neutral (N, park, P, reverse, R), 1 .. 10";
  return "";
}

std::vector<ValueCode> identity_values(dsp::Channel c) {
  std::vector<ValueCode> v;
  const int n = c == dsp::Channel::tcc_locked ? 3 : (c == dsp::Channel::gear ? config::max_gears + 1 : 0);
  for (int i = 0; i < n; ++i) v.push_back({static_cast<double>(i), static_cast<double>(i)});
  return v;
}

std::string code_name(dsp::Channel c, double code) {
  const long k = std::lround(code);
  if (c == dsp::Channel::tcc_locked && k >= 0 && k < 3) return std::string(tcc_names[static_cast<std::size_t>(k)]);
  if (c == dsp::Channel::gear && k == 0) return "neutral";
  return std::to_string(k);
}

}  // namespace dl::pipeline

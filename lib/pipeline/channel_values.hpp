// channel_values.hpp — enumerated channels: what their values mean, and how a binding maps a
// vehicle's encoding onto it.
//
// Design note. Two channels are enumerations the pipeline acts on: tcc_locked (the TCM's
// lock-up state: 0 open, 1 slipping, 2 locked) and gear (0 neutral/park/reverse, 1..10). A
// foreign DBC may encode them otherwise (0 = unlocked / 1 = locked), so a binding may carry a
// value map, `values: {0: open, 1: locked}`, or `values: dbc` to take the labels of the DBC's
// VAL_ table. Without one, the channel's own codes are expected. Either way the pipeline maps
// each decoded value through a fixed table; a value outside it is counted, reported and dropped,
// never reinterpreted.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dsp/channels.hpp"

namespace dl::pipeline {

struct ValueCode {
  double value = 0.0;  // as decoded (DBC physical value)
  double code = 0.0;   // the channel's code
  friend bool operator==(const ValueCode&, const ValueCode&) = default;
};

// True for the channels with a vocabulary (tcc_locked, gear).
[[nodiscard]] bool is_enumerated(dsp::Channel c) noexcept;
// The code of a label ("open", "Locked", "unlocked", "N", "3", ...), case and spaces ignored;
// nullopt when the channel has no such label.
[[nodiscard]] std::optional<double> code_of(dsp::Channel c, std::string_view label);
// The labels the channel understands, for an error message.
[[nodiscard]] std::string vocabulary_text(dsp::Channel c);
// The channel's own codes as the identity map (what is expected without a value map).
[[nodiscard]] std::vector<ValueCode> identity_values(dsp::Channel c);
// The name of a code ("locked", "3"), for messages.
[[nodiscard]] std::string code_name(dsp::Channel c, double code);

}  // namespace dl::pipeline

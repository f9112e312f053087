// pipeline_warnings.hpp — what the input failed to give, in sentences a user can act on.
//
// Design note. The pipeline counts every problem on its frame path (diagnostics, MessageHealth,
// FrameNotice) and never prints; this file turns those counts into warnings, off the real-time
// path (it allocates). Three moments: at configuration (a fallback the binding forces: no pedal
// means a torque trigger, no seat accelerometer means TOSSd for VDV), per frame (a notice: the
// owner adds its file:line or bus time), and over the run so far (a bound channel never seen,
// none seen at all, mostly unknown ids, a gear channel that never names a gear, a bound message
// whose frames are too short). `driveline analyze` prints them as `warning: FILE[:LINE]: text`
// and lists them in its JSON (diagnostics.warnings); the daemon logs them.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "pipeline/pipeline.hpp"

namespace dl::pipeline {

enum class WarningKind : std::uint8_t {
  time_glitch,          // one frame's timestamp out of line: dropped
  time_jump,            // the clock jumped: a new segment
  dlc_mismatch,         // a bound message's frames have another length than the DBC's
  decode_failure,       // a bound message's frames did not carry its bound signals
  fallback,             // a channel is not bound: a feature is off or computed another way
  channel_never_seen,   // a bound channel had no sample in the whole input
  no_bound_channel,     // not one bound channel had a sample: the wrong DBC or log?
  channel_gaps,         // a bound channel stopped for longer than its staleness limit
  channel_nonfinite,    // a bound channel carried NaN or infinite values
  unknown_ids,          // most frames have ids the DBC does not know
  gear_never_reported,  // the gear channel never named a driving gear
  unexpected_value,     // an enumerated channel said a value outside its map (dropped)
  tcc_encoding,         // the lock-up state disagrees with the engine-TIS flare: a misread encoding?
  coarse_speed,         // the lash's downstream speed is a count too coarse to resolve the lash
  misaligned_channels,  // the speeds lag the torque (or lead it) beyond the declared latencies
  notices_dropped,      // the owner did not drain the notices in time
  log,                  // the input itself (the owner's: an empty log, ...)
};
[[nodiscard]] std::string_view to_string(WarningKind kind) noexcept;

struct Warning {
  WarningKind kind = WarningKind::log;
  std::uint64_t frame = 0;  // ordinal of the frame it concerns (1-based push order); 0: the run
  std::string text;
};

[[nodiscard]] WarningKind warning_kind(NoticeKind kind) noexcept;
// The sentence for a notice, without the place (the owner knows the file:line of n.frame).
[[nodiscard]] std::string describe(const FrameNotice& n, const can::Codec& codec);

// The fallbacks the configuration takes (fixed once the pipeline is built).
[[nodiscard]] std::vector<Warning> fallback_warnings(const Pipeline& p);
// What the input so far failed to give; call after finish() for the whole run.
[[nodiscard]] std::vector<Warning> run_warnings(const Pipeline& p);

}  // namespace dl::pipeline

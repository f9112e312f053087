// frame_clock.hpp — the time model of a frame stream: a glitched timestamp or a discontinuity.
//
// Design note. Logs and buses carry timestamps a pipeline cannot take on trust: a logger stamps
// one frame from a wrong clock (a glitch), or the stream jumps for good (two recordings
// concatenated, halves swapped, the host clock set). A frame more than `max_forward_jump_s`
// newer or `max_backward_jump_s` older than the newest accepted one is out of line. It is held
// back until the next frame tells which it was: if that one continues the old timeline, the held
// frame was a glitch (dropped, counted); if it continues the held frame, the stream jumped: the
// owner ends the current segment and starts a new one at the held frame. So one bad stamp costs
// one frame, a jump never fills the analysis grid with rows, and the work per frame stays
// bounded whatever the timestamps are. Gaps shorter than the forward limit stay ordinary gaps
// (the resamplers count them). All frames of a stream share one clock: candump and the kernel
// stamp every interface from the same host clock, and the pipeline merges them onto one grid.
#pragma once

#include <cmath>
#include <cstdint>

namespace dl::pipeline {

struct FrameClockConfig {
  double max_forward_jump_s = 2.0;   // newer by more: out of line (a 1 s bus gap is still a gap)
  double max_backward_jump_s = 0.5;  // older by more: out of line (less: a late frame, dropped)
};

enum class ClockStep : std::uint8_t {
  accept,              // in line: process the frame
  hold,                // out of line: keep it until the next frame tells
  glitch_then_accept,  // the held frame was a glitch (drop it); process this one
  glitch_then_hold,    // the held frame was a glitch (drop it); hold this one instead
  jump,                // the stream jumped at the held frame: new segment, process held then this
};

class FrameClock {
 public:
  // False (configuration unchanged) unless both limits are finite and positive.
  bool configure(const FrameClockConfig& config) noexcept {
    if (!(std::isfinite(config.max_forward_jump_s) && config.max_forward_jump_s > 0.0 &&
          std::isfinite(config.max_backward_jump_s) && config.max_backward_jump_s > 0.0))
      return false;
    forward_ns_ = std::llround(config.max_forward_jump_s * 1e9);
    backward_ns_ = std::llround(config.max_backward_jump_s * 1e9);
    have_ = holding_ = false;
    return true;
  }

  [[nodiscard]] ClockStep step(std::int64_t t_ns) noexcept {
    if (!have_) {
      have_ = true;
      newest_ns_ = t_ns;
      return ClockStep::accept;
    }
    if (!holding_) {
      if (in_line(newest_ns_, t_ns)) return take(t_ns), ClockStep::accept;
      holding_ = true;
      held_ns_ = t_ns;
      reference_ns_ = newest_ns_;
      return ClockStep::hold;
    }
    if (in_line(newest_ns_, t_ns)) {
      holding_ = false;
      return take(t_ns), ClockStep::glitch_then_accept;
    }
    if (in_line(held_ns_, t_ns)) {
      holding_ = false;
      newest_ns_ = held_ns_;
      return take(t_ns), ClockStep::jump;
    }
    held_ns_ = t_ns;
    return ClockStep::glitch_then_hold;
  }

  // End of input with a frame held: nothing followed it, so it is dropped as a glitch.
  [[nodiscard]] bool drop_held() noexcept {
    const bool was = holding_;
    holding_ = false;
    return was;
  }
  [[nodiscard]] bool holding() const noexcept { return holding_; }
  [[nodiscard]] std::int64_t newest_ns() const noexcept { return newest_ns_; }
  // The newest accepted time when the held frame came (what it was out of line with).
  [[nodiscard]] std::int64_t reference_ns() const noexcept { return reference_ns_; }

 private:
  // Within the limits, computed without overflow for any pair of int64 times.
  [[nodiscard]] bool in_line(std::int64_t reference_ns, std::int64_t t_ns) const noexcept {
    if (t_ns >= reference_ns)
      return static_cast<std::uint64_t>(t_ns) - static_cast<std::uint64_t>(reference_ns) <=
             static_cast<std::uint64_t>(forward_ns_);
    return static_cast<std::uint64_t>(reference_ns) - static_cast<std::uint64_t>(t_ns) <=
           static_cast<std::uint64_t>(backward_ns_);
  }
  void take(std::int64_t t_ns) noexcept {
    if (t_ns > newest_ns_) newest_ns_ = t_ns;
  }

  std::int64_t forward_ns_ = 2'000'000'000;
  std::int64_t backward_ns_ = 500'000'000;
  bool have_ = false;
  bool holding_ = false;
  std::int64_t newest_ns_ = 0;
  std::int64_t held_ns_ = 0;
  std::int64_t reference_ns_ = 0;
};

}  // namespace dl::pipeline

// sensors.hpp — the instrumentation of the twin: how the truth becomes measurements.
//
// Design note. Speeds are measured the way a transmission or ABS controller measures them: a
// tone wheel with N teeth passes a pickup. Each tooth edge sits off its nominal angle by a fixed
// error (a pattern drawn once per wheel from the seeded generator, zero mean so the wheel closes
// on itself; its rms is the configured fraction of the pitch); every edge is time-stamped with
// the input-capture timer's resolution. At each message slot one of two methods gives the speed:
//   edge_timed       edges counted since the previous slot times the nominal pitch over the
//                    time between the previous slot's last edge and this slot's last edge (a
//                    window that ends at the last edge: little delay, little quantisation);
//   count_per_cycle  edges counted in the cycle that ends at this slot times the nominal pitch
//                    over the cycle time (the cheap ECU way): quantised to one tooth per cycle
//                    and, being the mean over the cycle, half a cycle late.
// Both give the real artefacts: speed quantisation that worsens at low speed, tooth-order noise,
// and delay. The strain bridge and the accelerometers are first-order low-passes of the true
// signal (or no filter at all: bandwidth 0 is an instant channel) with Gaussian noise at their
// sampling instant, rounded to their resolution (the ADC step). Random numbers come from one
// seeded generator, so a scenario seed reproduces a recording bit for bit.
// Nothing here allocates after configure().
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "twin/params.hpp"

namespace dl::twin {

// xoshiro256** (Blackman & Vigna): a small, fast generator for the noise of ~2000 frames per
// simulated second; seeded through splitmix64 so any 64-bit seed gives a good state.
class Rng {
 public:
  using result_type = std::uint64_t;
  explicit Rng(std::uint64_t seed = 1) noexcept {
    for (auto& s : s_) {
      seed += 0x9E3779B97F4A7C15ULL;
      std::uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      s = z ^ (z >> 31);
    }
  }
  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return ~0ULL; }
  result_type operator()() noexcept {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) from the top 53 bits.
  double uniform() noexcept { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }
  friend bool operator==(const Rng&, const Rng&) = default;

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

class ToothedWheel {
 public:
  static constexpr int max_teeth = 400;
  // Edges kept for count_per_cycle: those stamped after a slot but seen in the step that
  // reached it. A step (<= 2 ms) passes at most ~40 edges of a 400-tooth wheel at 6000 rpm.
  static constexpr std::size_t recent_edges = 64;
  // Draws the wheel's pitch-error pattern from `rng` (teeth normal draws, whatever the rms, so
  // one wheel's rms does not move another's pattern). `method` must not be inherit.
  void configure(int teeth, double timer_resolution_s, double pitch_error_rms, Rng& rng,
                 SpeedMethod method = SpeedMethod::edge_timed);
  // Starts at angle (rad) with speed (rad/s); the first sample reports that speed.
  void reset(double t_s, double angle_rad, double speed_rad_s) noexcept;
  // The shaft moved from angle a0 at t0 to a1 at t1 (one integration step; linear in between).
  // count_per_cycle needs every step up to (or past) the slot it samples next.
  void update(double t0_s, double a0_rad, double t1_s, double a1_rad) noexcept;
  // Speed measured at the slot `t_s` (rad/s); holds the last value when nothing was counted.
  [[nodiscard]] double sample(double t_s) noexcept;
  [[nodiscard]] SpeedMethod method() const noexcept { return method_; }

 private:
  [[nodiscard]] double edge_angle(std::int64_t k) const noexcept;
  void count_edges(double t0_s, double a0_rad, double scale_s_per_rad, double a1_rad) noexcept;
  [[nodiscard]] double sample_count(double t_s) noexcept;
  int teeth_ = 60;
  SpeedMethod method_ = SpeedMethod::edge_timed;
  double pitch_ = 0.0;
  double timer_ = 1e-6;
  double inv_timer_ = 1e6;
  std::array<double, max_teeth> error_{};  // pitch error per tooth, fraction of the pitch
  std::int64_t next_edge_ = 0;
  int next_tooth_ = 0;  // next_edge_ modulo teeth_
  double next_angle_ = 0.0;
  std::int64_t edges_ = 0;
  double last_edge_t_ = 0.0;
  double ref_edge_t_ = 0.0;
  bool have_ref_ = false;
  double speed_ = 0.0;
  // count_per_cycle: every edge's stamp in a ring, the running count and the previous slot.
  std::array<double, recent_edges> recent_t_{};
  std::int64_t counted_ = 0;
  std::int64_t counted_at_slot_ = 0;
  double slot_t_ = 0.0;
};

// First-order low-pass updated at irregular instants, noise and rounding at sampling.
class AnalogChannel {
 public:
  // bandwidth_hz 0: no filter, the channel is the value of its last update (an instant bridge).
  void configure(double bandwidth_hz, double noise_rms, double resolution) noexcept;
  [[nodiscard]] bool instant() const noexcept { return instant_; }
  void reset(double value) noexcept { y_ = value; }
  void update(double value, double dt_s) noexcept;
  [[nodiscard]] double sample(Rng& rng) noexcept;

 private:
  double tau_s_ = 0.0;
  bool instant_ = false;
  double noise_ = 0.0;
  double resolution_ = 0.0;
  double alpha_dt_s_ = -1.0;
  double alpha_ = 0.0;
  double y_ = 0.0;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

[[nodiscard]] inline double quantise(double value, double step) noexcept {
  return step > 0.0 ? step * static_cast<double>(static_cast<std::int64_t>(value / step + (value >= 0.0 ? 0.5 : -0.5)))
                    : value;
}

}  // namespace dl::twin

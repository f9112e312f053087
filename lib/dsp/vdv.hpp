// vdv.hpp — vibration dose value (Eq. 20), the TOSS-derivative acceleration (Eq. 21) and the
// torque-weighted VDV (Eq. 22) of the dissertation's Ch. 4, as streaming primitives.
//
// Design note. VDV = (integral of a_w^4 dt)^(1/4) over a window of T = 1.5 s (the dissertation's
// choice: a shuffle decays within 1.5 s), windows starting every hop = round(N (1 - overlap))
// samples, N = round(T fs). SlidingVdv keeps a fixed ring of the last N fourth powers and a
// compensated running sum, re-summed exactly once per N samples so round-off cannot drift; the
// integral is the rectangle rule sum(a^4)/fs (ISO 2631-1's discrete form). Non-finite samples add
// nothing and mark the windows that contain them invalid.
//
// The weighting is applied to the continuous stream (filter continuously, cut windows after), not
// per window: the dissertation's VDV() weights each Hann-tapered window in the frequency domain,
// which a streaming daemon cannot do and which the taper biases low. (Its listing also reads
// `sqrt(sqrt(trapz(xw.*xw.*xw)*dt))`, a cube under a fourth root, which we take for a transcription
// slip: Eq. 20 and ISO 2631-1 use the fourth power, and so do we.)
//
// TWVDV, as the dissertation's code treats the torque: the torque's first difference, weighted by
// the same ISO weighting as the acceleration, gives a torque dose VDV_tq. Two combinations:
//   TwvdvForm::product_eq22        TWVDV = VDV_a * VDV_tq          (Eq. 22 as printed; default)
//   TwvdvForm::geometric_mean_code TWVDV = sqrt(VDV_a * VDV_tq)    (jefvdvat/VDV: tqwvdv)
// Both are computed for every window; `form` selects which one twvdv() reports. The code's
// difference is [diff(tq); 0] (a forward difference, one sample ahead); streaming uses the
// backward difference tq[n] - tq[n-1], the same sequence one sample later. The difference is per
// sample by default, as in the code; TorqueDifference::per_second scales it by fs (Nm/s) so doses
// do not depend on the analysis rate.
//
// TOSSd (Eq. 21): x'' = 2 pi r_tire eff d(omega_TOS)/dt / (60 i_FDR), omega_TOS in rpm, from the
// backward difference of the output speed. Result in m/s^2 (and g for comparison with the seat
// accelerometer, standard gravity 9.80665 m/s^2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "dsp/iso2631.hpp"
#include "dsp/sos.hpp"

namespace dl::dsp {

inline constexpr double standard_gravity_mps2 = 9.80665;

struct VdvConfig {
  double sample_rate_hz = 500.0;
  double window_s = 1.5;
  double overlap = 0.75;  // fraction of a window shared with the next one, [0, 1)
};

struct VdvWindow {
  std::uint64_t first_sample = 0;  // index of the window's first sample in the stream
  std::size_t samples = 0;
  double vdv = 0.0;             // (sum a^4 / fs)^(1/4), input unit * s^(1/4)
  std::size_t bad_samples = 0;  // non-finite inputs inside the window
  [[nodiscard]] bool valid() const noexcept { return bad_samples == 0; }
};

class SlidingVdv {
 public:
  // Allocates the ring (N fourth powers); false for an invalid configuration (then inert).
  bool configure(const VdvConfig& config);
  void reset() noexcept;
  // Adds one (already weighted) sample; true when a window completed with it (see last()).
  bool process(double a_w) noexcept;
  [[nodiscard]] const VdvWindow& last() const noexcept { return last_; }
  [[nodiscard]] std::size_t window_samples() const noexcept { return n_; }
  [[nodiscard]] std::size_t hop_samples() const noexcept { return hop_; }
  [[nodiscard]] bool valid() const noexcept { return n_ > 0; }

 private:
  void add(double v) noexcept;
  void resum() noexcept;

  std::vector<double> ring_;  // fourth powers, sized once in configure()
  std::vector<std::uint8_t> bad_;
  std::size_t n_ = 0;
  std::size_t hop_ = 1;
  double fs_hz_ = 0.0;
  std::size_t pos_ = 0;
  std::uint64_t count_ = 0;
  double sum_ = 0.0;
  double comp_ = 0.0;  // Neumaier compensation of sum_
  std::size_t bad_in_window_ = 0;
  std::size_t since_resum_ = 0;
  VdvWindow last_{};
};

// Eq. 21 with a backward difference; the first sample after configure()/reset() gives 0.
struct TossdConfig {
  double sample_rate_hz = 500.0;
  double tire_radius_m = 0.4;
  double final_drive_ratio = 3.73;
  double efficiency = 1.0;  // "eff" of Eq. 21
};

class TossdEstimator {
 public:
  bool configure(const TossdConfig& config) noexcept;
  void reset() noexcept { primed_ = false; }
  // Longitudinal acceleration in m/s^2 from the output speed in rpm; non-finite input gives 0
  // and re-primes on the next finite sample (counted).
  [[nodiscard]] double process_mps2(double toss_rpm) noexcept;
  [[nodiscard]] double process_g(double toss_rpm) noexcept { return process_mps2(toss_rpm) / standard_gravity_mps2; }
  [[nodiscard]] std::uint64_t nonfinite_inputs() const noexcept { return nonfinite_; }
  [[nodiscard]] bool valid() const noexcept { return gain_ != 0.0; }

 private:
  double gain_ = 0.0;  // 2 pi r eff fs / (60 i_FDR): rpm per sample -> m/s^2
  double previous_rpm_ = 0.0;
  bool primed_ = false;
  std::uint64_t nonfinite_ = 0;
};

enum class TwvdvForm : std::uint8_t { product_eq22, geometric_mean_code };
enum class TorqueDifference : std::uint8_t { per_sample, per_second };

struct TwvdvConfig {
  VdvConfig vdv{};
  IsoWeighting weighting = IsoWeighting::wk;  // the dissertation uses Wk for every VDV
  TwvdvForm form = TwvdvForm::product_eq22;
  TorqueDifference torque_difference = TorqueDifference::per_sample;
};

struct TwvdvWindow {
  std::uint64_t first_sample = 0;
  std::size_t samples = 0;
  double vdv_accel = 0.0;        // VDV of the weighted acceleration
  double vdv_torque = 0.0;       // VDV of the weighted torque difference
  double twvdv_product = 0.0;    // Eq. 22
  double twvdv_geometric = 0.0;  // the dissertation code's sqrt(VDV_a * VDV_tq)
  double twvdv = 0.0;            // the configured form
  bool valid = false;            // no non-finite input in either channel
};

// VDV of one acceleration channel: ISO weighting + SlidingVdv.
class VdvMeter {
 public:
  bool configure(const VdvConfig& vdv, IsoWeighting weighting);
  void reset() noexcept;
  bool process(double accel) noexcept;
  [[nodiscard]] const VdvWindow& last() const noexcept { return vdv_.last(); }
  [[nodiscard]] const SosFilter& weighting_filter() const noexcept { return weighting_; }

 private:
  SosFilter weighting_{};
  SlidingVdv vdv_{};
};

// Acceleration and torque side by side on the same grid.
class TwvdvMeter {
 public:
  bool configure(const TwvdvConfig& config);
  void reset() noexcept;
  // One grid sample of acceleration (any unit) and torque (Nm); true when a window completed.
  bool process(double accel, double torque_nm) noexcept;
  [[nodiscard]] const TwvdvWindow& last() const noexcept { return last_; }

 private:
  TwvdvConfig config_{};
  SosFilter weight_accel_{};
  SosFilter weight_torque_{};
  SlidingVdv vdv_accel_{};
  SlidingVdv vdv_torque_{};
  double previous_torque_ = 0.0;
  bool torque_primed_ = false;
  double diff_scale_ = 1.0;
  TwvdvWindow last_{};
};

}  // namespace dl::dsp

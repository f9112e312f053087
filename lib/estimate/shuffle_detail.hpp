// shuffle_detail.hpp — internal: the shuffle estimator's workspace and its two methods.
//
// Every buffer is sized in configure(). The small dense problems (Gram matrix of the Hankel
// matrix, pencil, amplitude and Levenberg–Marquardt normal equations) use Eigen matrices with a
// compile-time maximum size, so neither they nor the solvers working on them touch the heap; the
// per-sample buffers are std::vectors sized once.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "dsp/sos.hpp"
#include "estimate/shuffle.hpp"

namespace dl::estimate::detail {

inline constexpr int max_gram = 64;                        // pencil parameter L + 1
inline constexpr int max_order = 18;                       // model order M + 2 (the consistency run)
inline constexpr int max_nuisance = 2;                     // other modes fitted beside the shuffle
inline constexpr int max_lm = 3 + 4 * (1 + max_nuisance);  // trend c0 c1 c2, then a b sigma omega per mode

using GramMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_gram, max_gram>;
using SubspaceMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_gram, max_order>;
using OrderMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_order, max_order>;
using OrderVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_order, 1>;
using LmMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, max_lm, max_lm>;
using LmVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, max_lm, 1>;

struct Pole {
  double sigma_per_s = 0.0;
  double omega_rad_s = 0.0;
  double amplitude = 0.0;  // least-squares amplitude on the span (normalised units)
};

// The oscillatory poles (Im > 0) of one pencil run; `shuffle` indexes the largest in-band one.
struct PencilPoles {
  std::array<Pole, max_order / 2> pole{};
  int count = 0;
  int shuffle = -1;
  [[nodiscard]] bool found() const noexcept { return shuffle >= 0; }
  [[nodiscard]] const Pole& best() const noexcept { return pole[static_cast<std::size_t>(shuffle)]; }
};

struct PencilWorkspace {
  GramMatrix gram;
  Eigen::SelfAdjointEigenSolver<GramMatrix> gram_eig;
  SubspaceMatrix v1, v2;
  OrderMatrix normal, phi;
  Eigen::ColPivHouseholderQR<OrderMatrix> qr;
  Eigen::EigenSolver<OrderMatrix> phi_eig;
  OrderMatrix amp_normal;
  OrderVector amp_rhs, amp_coef;
  Eigen::ColPivHouseholderQR<OrderMatrix> amp_qr;
  LmMatrix jtj, trial_a;
  LmVector jtr, p, trial, step, jrow;
  Eigen::LDLT<LmMatrix> lm_ldlt;
  std::vector<double> basis;  // decimated samples x model order, row-major
  PencilWorkspace();
};

struct ShuffleWorkspace {
  std::size_t n_max = 0;
  dsp::SosCoefficients highpass{}, lowpass{};
  std::vector<double> band;     // band-passed window
  std::vector<double> stage;    // between the two band-pass stages
  std::vector<double> scratch;  // sosfiltfilt padding
  std::vector<std::size_t> peaks;
  std::vector<std::uint8_t> peak_flags;
  std::vector<double> decimated;
  PencilWorkspace pencil;
};

// Zero-phase band-pass of window into ws.band (frqest's two Chebyshev II stages); false when the
// window is too short for the filters' padding.
bool bandpass(ShuffleWorkspace& ws, std::span<const double> window) noexcept;

// The window starts at the origin of the onset search (the trigger or the caller's onset).
// The checks both methods share, on a filled-in estimate: a decaying oscillation (0 < zeta < 1),
// no more damped than max_zeta, its frequency in the band. ok when all hold.
ShuffleStatus physical_status(const ShuffleConfig& c, const ShuffleEstimate& e) noexcept;

ShuffleEstimate run_peaks(const ShuffleConfig& c, ShuffleWorkspace& ws, std::span<const double> window) noexcept;
ShuffleEstimate run_pencil(const ShuffleConfig& c, ShuffleWorkspace& ws, std::span<const double> window) noexcept;

// The pencil stage alone on a decimated span (exposed for the consistency run and tests).
PencilPoles pencil_poles(const ShuffleConfig& c, PencilWorkspace& pw, std::span<const double> z, double rate_hz,
                         int order, int gram_size) noexcept;

}  // namespace dl::estimate::detail

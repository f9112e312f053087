// stats.cpp — Welford, P², the gated k-sigma statistics and the per-gear tables.
#include "estimate/stats.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dl::estimate {

// ---- Welford ----

void Welford::add(double x) noexcept {
  ++n_;
  const double d = x - mean_;
  mean_ += d / static_cast<double>(n_);
  m2_ += d * (x - mean_);
}

double Welford::variance() const noexcept { return n_ < 2 ? 0.0 : m2_ / static_cast<double>(n_ - 1); }
double Welford::stddev() const noexcept { return std::sqrt(variance()); }

// ---- P² (Jain & Chlamtac 1985) ----

P2Quantile::P2Quantile(double p) noexcept : p_(std::clamp(p, 1e-6, 1.0 - 1e-6)) {
  want_ = {1.0, 1.0 + 2.0 * p_, 1.0 + 4.0 * p_, 3.0 + 2.0 * p_, 5.0};
  inc_ = {0.0, p_ / 2.0, p_, (1.0 + p_) / 2.0, 1.0};
  pos_ = {1.0, 2.0, 3.0, 4.0, 5.0};
}

void P2Quantile::add(double x) noexcept {
  if (n_ < 5) {
    q_[n_++] = x;
    if (n_ == 5) std::sort(q_.begin(), q_.end());
    return;
  }
  ++n_;
  std::size_t k = 0;
  if (x < q_[0]) {
    q_[0] = x;
  } else if (x >= q_[4]) {
    q_[4] = std::max(q_[4], x);
    k = 3;
  } else {
    while (k < 3 && x >= q_[k + 1]) ++k;
  }
  for (std::size_t i = k + 1; i < 5; ++i) pos_[i] += 1.0;
  for (std::size_t i = 0; i < 5; ++i) want_[i] += inc_[i];
  for (std::size_t i = 1; i < 4; ++i) {
    const double d = want_[i] - pos_[i];
    if ((d >= 1.0 && pos_[i + 1] - pos_[i] > 1.0) || (d <= -1.0 && pos_[i - 1] - pos_[i] < -1.0)) {
      const double s = d >= 0.0 ? 1.0 : -1.0;
      // Piecewise-parabolic prediction; linear when it would leave the neighbours' bracket.
      const double qp = q_[i] + s / (pos_[i + 1] - pos_[i - 1]) *
                                    ((pos_[i] - pos_[i - 1] + s) * (q_[i + 1] - q_[i]) / (pos_[i + 1] - pos_[i]) +
                                     (pos_[i + 1] - pos_[i] - s) * (q_[i] - q_[i - 1]) / (pos_[i] - pos_[i - 1]));
      if (q_[i - 1] < qp && qp < q_[i + 1]) {
        q_[i] = qp;
      } else {
        const std::size_t j = s > 0.0 ? i + 1 : i - 1;
        q_[i] += s * (q_[j] - q_[i]) / (pos_[j] - pos_[i]);
      }
      pos_[i] += s;
    }
  }
}

double P2Quantile::value() const noexcept {
  if (n_ == 0) return 0.0;
  if (n_ >= 5) return q_[2];
  // Exact quantile of the few values (numpy's linear interpolation).
  std::array<double, 5> v = q_;
  std::sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n_));
  const double at = p_ * static_cast<double>(n_ - 1);
  const auto lo = static_cast<std::size_t>(at);
  const std::size_t hi = std::min<std::size_t>(lo + 1, n_ - 1);
  return v[lo] + (at - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// ---- gated statistics ----

namespace detail {

namespace {

// sqrt of the variance ratio of a standard normal truncated to [-k, k].
double truncated_std_ratio(double k) noexcept {
  const double phi = std::exp(-0.5 * k * k) / std::sqrt(2.0 * std::numbers::pi);
  const double mass = std::erf(k / std::numbers::sqrt2);
  return std::sqrt(std::max(1e-6, 1.0 - 2.0 * k * phi / mass));
}

template <std::size_t N>
bool finite(const std::array<double, N>& x) noexcept {
  return std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); });
}

double median_of(std::array<double, 16>& v, std::size_t n) noexcept {
  std::sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n));
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The settings in their ranges (a non-finite sigma takes the default): one rule for every table.
RobustStatsConfig clamped(const RobustStatsConfig& c) noexcept {
  RobustStatsConfig out = c;
  out.reject_sigma = std::clamp(std::isfinite(c.reject_sigma) ? c.reject_sigma : 2.0, 1.0, 10.0);
  out.min_count = std::clamp<std::uint32_t>(c.min_count, 3, 16);
  out.min_gate_rel = std::clamp(std::isfinite(c.min_gate_rel) ? c.min_gate_rel : 0.002, 0.0, 0.1);
  return out;
}

}  // namespace

template <std::size_t N>
bool GatedStats<N>::configure(const RobustStatsConfig& c) noexcept {
  config_ = clamped(c);
  truncation_std_ratio_ = truncated_std_ratio(config_.reject_sigma);
  reset();
  return config_.reject_sigma == c.reject_sigma && config_.min_count == c.min_count;
}

template <std::size_t N>
void GatedStats<N>::reset() noexcept {
  warm_n_ = 0;
  warmed_ = false;
  w_ = {};
  median_.fill(P2Quantile(0.5));
  rejected_ = 0;
  nonfinite_ = 0;
}

template <std::size_t N>
double GatedStats<N>::gate_sigma() const noexcept {
  return w_[0].stddev() / truncation_std_ratio_;
}

template <std::size_t N>
AddResult GatedStats<N>::test(double x0) const noexcept {
  if (!std::isfinite(x0)) return AddResult::nonfinite;
  if (!warmed_) return AddResult::pending;
  // With every accepted value (nearly) equal the gate would shut on any other: a relative floor.
  const double sigma = std::max(gate_sigma(), std::max(1e-9, config_.min_gate_rel) * std::abs(w_[0].mean()));
  return std::abs(x0 - w_[0].mean()) > config_.reject_sigma * sigma ? AddResult::rejected : AddResult::accepted;
}

template <std::size_t N>
void GatedStats<N>::accept(const Entry& x) noexcept {
  for (std::size_t i = 0; i < N; ++i) {
    w_[i].add(x[i]);
    median_[i].add(x[i]);
  }
}

// Median and MAD of component 0 over the warm-up entries; entries beyond k robust sigmas are
// rejected, the rest are accepted in their arrival order.
template <std::size_t N>
void GatedStats<N>::screen_warmup() noexcept {
  const std::size_t n = warm_n_;
  std::array<double, 16> v{};
  for (std::size_t i = 0; i < n; ++i) v[i] = warm_[i][0];
  const double med = median_of(v, n);
  double mean_abs = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = std::abs(warm_[i][0] - med);
    mean_abs += v[i];
  }
  mean_abs /= static_cast<double>(n);
  double sigma = 1.4826 * median_of(v, n);
  // Over half the values identical: the MAD is 0; fall back to the mean absolute deviation
  // (sigma sqrt(2/pi) for a normal sample), which an outlier among equal values still exceeds.
  if (sigma == 0.0) sigma = 1.2533 * mean_abs;
  sigma = std::max(sigma, config_.min_gate_rel * std::abs(med));
  // A MAD from a handful of values is itself noisy: screen at the modified z-score 3.5
  // (Iglewicz & Hoaglin) unless the configured k is wider.
  const double k = std::max(config_.reject_sigma, 3.5);
  for (std::size_t i = 0; i < n; ++i) {
    if (sigma > 0.0 && std::abs(warm_[i][0] - med) > k * sigma) {
      ++rejected_;
    } else {
      accept(warm_[i]);
    }
  }
  warmed_ = true;
}

template <std::size_t N>
AddResult GatedStats<N>::add(const Entry& x) noexcept {
  if (!finite(x)) {
    ++nonfinite_;
    return AddResult::nonfinite;
  }
  if (!warmed_) {
    warm_[warm_n_++] = x;
    if (warm_n_ >= config_.min_count) screen_warmup();
    return AddResult::pending;
  }
  const AddResult r = test(x[0]);
  if (r == AddResult::rejected) {
    ++rejected_;
  } else {
    accept(x);
  }
  return r;
}

template <std::size_t N>
StatsSummary GatedStats<N>::summary(std::size_t component) const noexcept {
  StatsSummary s;
  s.rejected = rejected_;
  s.nonfinite = nonfinite_;
  if (component >= N) return s;
  if (warmed_) {
    s.n = w_[component].count();
    s.mean = w_[component].mean();
    s.std = w_[component].stddev();
    s.median = median_[component].value();
    return s;
  }
  // Still warming up: plain statistics of what is there.
  Welford w;
  std::array<double, 16> v{};
  for (std::size_t i = 0; i < warm_n_; ++i) {
    w.add(warm_[i][component]);
    v[i] = warm_[i][component];
  }
  s.n = w.count();
  s.mean = w.mean();
  s.std = w.stddev();
  s.median = warm_n_ > 0 ? median_of(v, warm_n_) : 0.0;
  return s;
}

template class GatedStats<1>;
template class GatedStats<3>;

}  // namespace detail

// ---- intervals ----

double t975(std::uint64_t df) noexcept {
  static constexpr std::array<double, 31> table{
      1.959964, 12.706205, 4.302653, 3.182446, 2.776445, 2.570582, 2.446912, 2.364624, 2.306004, 2.262157, 2.228139,
      2.200985, 2.178813,  2.160369, 2.144787, 2.131450, 2.119905, 2.109816, 2.100922, 2.093024, 2.085963, 2.079614,
      2.073873, 2.068658,  2.063899, 2.059539, 2.055529, 2.051831, 2.048407, 2.045230, 2.042272};  // scipy t.ppf
  if (df < table.size()) return table[df];
  // Cornish-Fisher expansion about z (error < 1e-4 beyond 30 dof).
  const double z = table[0], v = static_cast<double>(df);
  return z + (z * z * z + z) / (4.0 * v) + (5.0 * std::pow(z, 5) + 16.0 * z * z * z + 3.0 * z) / (96.0 * v * v);
}

std::size_t mad_screen(const double* x, std::size_t n, double k, bool* keep, double* scratch) noexcept {
  for (std::size_t i = 0; i < n; ++i) keep[i] = true;
  if (n < 5) return n;
  const auto median = [&]() {
    std::sort(scratch, scratch + n);
    return n % 2 == 1 ? scratch[n / 2] : 0.5 * (scratch[n / 2 - 1] + scratch[n / 2]);
  };
  std::copy(x, x + n, scratch);
  const double med = median();
  double mean_abs = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    scratch[i] = std::abs(x[i] - med);
    mean_abs += scratch[i];
  }
  double sigma = 1.4826 * median();
  if (sigma == 0.0) sigma = 1.2533 * mean_abs / static_cast<double>(n);  // over half identical
  const double limit = std::max(k, n < 8 ? 8.0 : 5.0) * sigma;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    keep[i] = !(sigma > 0.0 && std::abs(x[i] - med) > limit);
    if (keep[i]) ++kept;
  }
  return kept;
}

// ---- shuffle: gated figures, intervals from the screened history ----

void ShuffleStats::configure(const RobustStatsConfig& c) noexcept {
  g_.configure(c);
  screen_k_ = detail::clamped(c).reject_sigma;
  h_n_ = 0;
  h_next_ = 0;
}

AddResult ShuffleStats::add(double freq_hz, double zeta, double amplitude) noexcept {
  const AddResult r = g_.add({freq_hz, zeta, amplitude});
  if (r == AddResult::nonfinite) return r;
  h_[0][h_next_] = freq_hz;
  h_[1][h_next_] = zeta;
  h_next_ = (h_next_ + 1) % history_capacity;
  h_n_ = std::min(h_n_ + 1, history_capacity);
  return r;
}

ShuffleStatsSummary ShuffleStats::summary() const noexcept {
  ShuffleStatsSummary out{g_.summary(0), g_.summary(1), g_.summary(2), {}, {}};
  std::array<bool, history_capacity> keep{};
  std::array<double, history_capacity> scratch{};
  const std::size_t kept = mad_screen(h_[0].data(), h_n_, screen_k_, keep.data(), scratch.data());
  if (kept < 2) return out;
  std::array<Interval*, 2> dst{&out.freq_ci95_hz, &out.zeta_ci95};
  for (std::size_t c = 0; c < 2; ++c) {
    Welford w;
    for (std::size_t i = 0; i < h_n_; ++i) {
      if (keep[i]) w.add(h_[c][i]);
    }
    const double half = t975(kept - 1) * w.stddev() / std::sqrt(static_cast<double>(kept));
    *dst[c] = {true, w.mean() - half, w.mean() + half};
  }
  return out;
}

// ---- lash: stored values, MAD screen over all, inverse-variance mean ----

void LashStats::configure(const RobustStatsConfig& c) noexcept {
  config_ = detail::clamped(c);
  reset();
}

void LashStats::reset() noexcept {
  n_ = 0;
  next_ = 0;
  evicted_ = 0;
  nonfinite_ = 0;
}

AddResult LashStats::add(double lash_deg, double sigma_deg, double k_drive_nm_per_deg,
                         double k_coast_nm_per_deg) noexcept {
  if (!std::isfinite(lash_deg) || !std::isfinite(sigma_deg) || !(sigma_deg > 0.0) ||
      !std::isfinite(k_drive_nm_per_deg) || !std::isfinite(k_coast_nm_per_deg)) {
    ++nonfinite_;
    return AddResult::nonfinite;
  }
  const std::size_t at = next_;
  v_[at] = {lash_deg, sigma_deg, k_drive_nm_per_deg, k_coast_nm_per_deg};
  next_ = (next_ + 1) % lash_capacity;
  if (n_ < lash_capacity) {
    ++n_;
  } else {
    ++evicted_;
  }
  if (n_ < config_.min_count) return AddResult::pending;
  std::array<bool, lash_capacity> keep{};
  (void)screen(keep);
  return keep[at] ? AddResult::accepted : AddResult::rejected;
}

namespace {

double median_sorted(std::array<double, LashStats::lash_capacity>& v, std::size_t n) noexcept {
  std::sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n));
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

std::size_t LashStats::screen(std::array<bool, lash_capacity>& keep) const noexcept {
  keep.fill(false);
  std::array<double, lash_capacity> x{}, scratch{};
  for (std::size_t i = 0; i < n_; ++i) x[i] = v_[i].lash_deg;
  return mad_screen(x.data(), n_, config_.reject_sigma, keep.data(), scratch.data());
}

LashStatsSummary LashStats::summary() const noexcept {
  LashStatsSummary out;
  out.stored = n_;
  out.evicted = evicted_;
  std::array<bool, lash_capacity> keep{};
  const std::size_t kept = screen(keep);
  out.lash_deg.rejected = n_ - kept;
  out.lash_deg.nonfinite = nonfinite_;
  if (kept == 0) return out;
  std::array<std::array<double, lash_capacity>, 3> sorted{};
  std::array<Welford, 3> plain{};
  double sw = 0.0, swx = 0.0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!keep[i]) continue;
    const LashEntry& e = v_[i];
    const std::array<double, 3> x{e.lash_deg, e.k_drive_nm_per_deg, e.k_coast_nm_per_deg};
    for (std::size_t c = 0; c < 3; ++c) {
      sorted[c][j] = x[c];
      plain[c].add(x[c]);
    }
    ++j;
    // A floor on sigma keeps one value from taking all the weight.
    const double s = std::max(e.sigma_deg, 1e-3 * std::abs(e.lash_deg));
    sw += 1.0 / (s * s);
    swx += e.lash_deg / (s * s);
  }
  const double wmean = swx / sw;
  double chi2 = 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!keep[i]) continue;
    const double s = std::max(v_[i].sigma_deg, 1e-3 * std::abs(v_[i].lash_deg));
    chi2 += (v_[i].lash_deg - wmean) * (v_[i].lash_deg - wmean) / (s * s);
  }
  std::array<StatsSummary*, 3> dst{&out.lash_deg, &out.k_drive_nm_per_deg, &out.k_coast_nm_per_deg};
  for (std::size_t c = 0; c < 3; ++c) {
    dst[c]->n = kept;
    dst[c]->mean = plain[c].mean();
    dst[c]->std = plain[c].stddev();
    dst[c]->median = median_sorted(sorted[c], kept);
  }
  out.lash_deg.mean = wmean;
  out.internal_sigma_deg = 1.0 / std::sqrt(sw);
  out.birge_ratio = kept >= 2 ? std::sqrt(chi2 / static_cast<double>(kept - 1)) : 0.0;
  const double half = std::max(t975(0) * out.internal_sigma_deg,
                               kept >= 2 ? t975(kept - 1) * out.internal_sigma_deg * out.birge_ratio : 0.0);
  out.lash_ci95_deg = {true, wmean - half, wmean + half};
  return out;
}

// ---- tables ----

void EstimateTables::configure(const RobustStatsConfig& c) noexcept {
  for (auto& g : shuffle_) {
    for (auto& k : g) {
      for (auto& l : k) l.configure(c);
    }
  }
  for (auto& l : lash_) l.configure(c);
}

namespace {
bool gear_ok(int gear) noexcept { return gear >= 1 && gear <= config::max_gears; }
std::size_t slot(int gear) noexcept { return static_cast<std::size_t>(gear - 1); }
std::size_t slot(EventKind k) noexcept { return k == EventKind::tip_in ? 0 : 1; }
std::size_t slot(Lockup l) noexcept { return l == Lockup::locked ? 0 : 1; }
}  // namespace

bool EstimateTables::add_shuffle(int gear, EventKind kind, double freq_hz, double zeta, double amplitude,
                                 AddResult* result, Lockup lockup) noexcept {
  if (!gear_ok(gear)) return false;
  const AddResult r = shuffle_[slot(gear)][slot(kind)][slot(lockup)].add(freq_hz, zeta, amplitude);
  if (result != nullptr) *result = r;
  return true;
}

bool EstimateTables::add_lash(int gear, double lash_deg, double sigma_deg, double k_drive_nm_per_deg,
                              double k_coast_nm_per_deg, AddResult* result) noexcept {
  if (!gear_ok(gear)) return false;
  const AddResult r = lash_[slot(gear)].add(lash_deg, sigma_deg, k_drive_nm_per_deg, k_coast_nm_per_deg);
  if (result != nullptr) *result = r;
  return true;
}

ShuffleStatsSummary EstimateTables::shuffle(int gear, EventKind kind, Lockup lockup) const noexcept {
  return gear_ok(gear) ? shuffle_[slot(gear)][slot(kind)][slot(lockup)].summary() : ShuffleStatsSummary{};
}

LashStatsSummary EstimateTables::lash(int gear) const noexcept {
  return gear_ok(gear) ? lash_[slot(gear)].summary() : LashStatsSummary{};
}

}  // namespace dl::estimate

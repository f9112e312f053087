// residual.cpp — simulated against recorded over the events' windows (replay.hpp, fit_over_events).
#include <algorithm>
#include <cmath>

#include "explain/replay.hpp"

namespace dl::explain {

namespace {

// Rows inside any selected event's window.
std::vector<bool> event_mask(const Replay& r, std::optional<detect::EventType> only, const WindowSpec& w) {
  const GridTraces& g = r.recorded;
  std::vector<bool> mask(g.size(), false);
  const double period_ns = 1e9 / g.rate_hz;
  for (const ReplayEvent& e : r.events) {
    if (only && e.type != *only) continue;
    const double at = static_cast<double>(e.t_ns - g.t0_ns) / period_ns;
    const double lo = std::max(0.0, std::floor(at - w.pre_s * g.rate_hz));
    const double hi = std::min(static_cast<double>(g.size()), std::ceil(at + w.post_s * g.rate_hz));
    for (auto i = static_cast<std::size_t>(lo); static_cast<double>(i) < hi; ++i) mask[i] = true;
  }
  return mask;
}

struct Sums {
  double r2 = 0.0, x2 = 0.0, offset2 = 0.0;
  std::size_t n = 0, windows = 0;
};

// One merged window [begin, end): residual and signal less their means, added to `s`.
void add_window(const std::vector<double>& x, const std::vector<double>& y, std::size_t begin, std::size_t end,
                Sums& s) {
  double sx = 0.0, sr = 0.0;
  std::size_t n = 0;
  for (std::size_t i = begin; i < end; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    sx += x[i];
    sr += x[i] - y[i];
    ++n;
  }
  if (n < 2) return;
  const double mx = sx / static_cast<double>(n);
  const double mr = sr / static_cast<double>(n);
  for (std::size_t i = begin; i < end; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    const double r = x[i] - y[i] - mr;
    s.r2 += r * r;
    s.x2 += (x[i] - mx) * (x[i] - mx);
  }
  s.offset2 += mr * mr;
  s.n += n;
  ++s.windows;
}

TraceFit fit_trace(const std::vector<double>& x, const std::vector<double>& y, const std::vector<bool>& mask) {
  Sums s;
  for (std::size_t i = 0; i < mask.size();) {
    if (!mask[i]) {
      ++i;
      continue;
    }
    std::size_t end = i;
    while (end < mask.size() && mask[end]) ++end;
    add_window(x, y, i, end, s);
    i = end;
  }
  TraceFit f;
  f.samples = s.n;
  f.windows = s.windows;
  if (s.n == 0) {
    f.nrmse = f.rms_residual = f.rms_signal = f.rms_offset = std::nan("");
    return f;
  }
  const auto n = static_cast<double>(s.n);
  f.rms_residual = std::sqrt(s.r2 / n);
  f.rms_signal = std::sqrt(s.x2 / n);
  f.nrmse = s.x2 > 0.0 ? std::sqrt(s.r2 / s.x2) : 0.0;
  f.rms_offset = std::sqrt(s.offset2 / static_cast<double>(s.windows));
  return f;
}

}  // namespace

std::array<TraceFit, trace_count> fit_over_events(const Replay& replay, std::optional<detect::EventType> only,
                                                  const WindowSpec& window) {
  const std::vector<bool> mask = event_mask(replay, only, window);
  std::array<TraceFit, trace_count> out{};
  for (std::size_t t = 0; t < trace_count; ++t) {
    out[t] = fit_trace(replay.recorded.value[t], replay.simulated.value[t], mask);
  }
  return out;
}

}  // namespace dl::explain

// evidence.cpp — the worst held-out events and their residual spectra (evidence.hpp).
#include "explain/evidence.hpp"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

namespace dl::explain {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

struct Span {
  std::size_t begin = 0, end = 0;
};

Span event_span(const GridTraces& g, const ReplayEvent& e, const EvidenceOptions& o) {
  const double at = g.row_of(e.t_ns);
  const double lo = std::max(0.0, std::floor(at - o.pre_s * g.rate_hz));
  const double hi = std::min(static_cast<double>(g.size()), std::ceil(at + o.post_s * g.rate_hz));
  return {static_cast<std::size_t>(lo), static_cast<std::size_t>(std::max(lo, hi))};
}

// Sum over the compared channels of (residual less its mean, times the channel's weight)^2 / n.
double score(const GridTraces& rec, const GridTraces& sim, const std::array<double, trace_count>& w, Span s) {
  double total = 0.0;
  for (std::size_t c = 0; c < trace_count; ++c) {
    if (w[c] == 0.0) continue;
    double sum = 0.0, sq = 0.0;
    std::size_t n = 0;
    for (std::size_t i = s.begin; i < s.end; ++i) {
      const double r = rec.value[c][i] - sim.value[c][i];
      if (!std::isfinite(r)) continue;
      sum += r;
      sq += r * r;
      ++n;
    }
    if (n > 1) total += w[c] * w[c] * (sq - sum * sum / static_cast<double>(n)) / static_cast<double>(n);
  }
  return total;
}

std::vector<double> decimate(const std::vector<double>& v, Span s, std::size_t stride) {
  std::vector<double> out;
  for (std::size_t b = s.begin; b < s.end; b += stride) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = b; i < std::min(b + stride, s.end); ++i) {
      if (!std::isfinite(v[i])) continue;
      sum += v[i];
      ++n;
    }
    out.push_back(n > 0 ? sum / static_cast<double>(n) : nan);
  }
  return out;
}

// Amplitude spectrum of x - y over the span (Hann, mean removed; gaps as zero residual).
std::vector<double> residual_spectrum(const std::vector<double>& x, const std::vector<double>& y, Span s) {
  const std::size_t n = s.end - s.begin;
  std::vector<double> r(n, 0.0);
  double mean = 0.0;
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = x[s.begin + i] - y[s.begin + i];
    if (std::isfinite(d)) {
      r[i] = d;
      mean += d;
      ++k;
    }
  }
  if (k > 0) mean /= static_cast<double>(k);
  double wsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(n));
    r[i] = std::isfinite(x[s.begin + i] - y[s.begin + i]) ? (r[i] - mean) * w : 0.0;
    wsum += w;
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spec;
  fft.fwd(spec, r);
  std::vector<double> amp(n / 2 + 1);
  for (std::size_t i = 0; i < amp.size(); ++i) amp[i] = (i == 0 ? 1.0 : 2.0) * std::abs(spec[i]) / wsum;
  return amp;
}

}  // namespace

std::vector<EventEvidence> worst_heldout_events(const Replayer& replayer, const Selection& sel,
                                                const EvidenceOptions& o) {
  const GridTraces& rec = replayer.recorded();
  const std::vector<ReplayEvent>& events = replayer.events();
  std::vector<EventEvidence> all;
  for (std::size_t i = 0; i < events.size() && i < sel.heldout_event.size(); ++i) {
    if (!sel.heldout_event[i]) continue;
    const Span s = event_span(rec, events[i], o);
    if (s.end - s.begin < 16) continue;
    EventEvidence e;
    e.event = i;
    e.type = events[i].type;
    e.gear = events[i].gear;
    e.t_event_s = static_cast<double>(events[i].t_ns - rec.t0_ns) * 1e-9;
    e.score_before = score(rec, sel.before.traces, sel.channel_weight, s);
    e.score_after = score(rec, sel.after.traces, sel.channel_weight, s);
    all.push_back(e);
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.score_before > b.score_before; });
  if (all.size() > o.events) all.resize(o.events);
  const auto stride = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(rec.rate_hz / o.rate_hz)));
  for (EventEvidence& e : all) {
    const Span s = event_span(rec, events[e.event], o);
    for (std::size_t b = s.begin; b < s.end; b += stride)
      e.t_s.push_back((static_cast<double>(b) + 0.5 * static_cast<double>(stride - 1)) / rec.rate_hz - e.t_event_s);
    for (std::size_t c = 0; c < trace_count; ++c) {
      if (sel.channel_weight[c] == 0.0) continue;
      const std::string name(trace_name(static_cast<Trace>(c)));
      e.traces.push_back({name, decimate(rec.value[c], s, stride), decimate(sel.before.traces.value[c], s, stride),
                          decimate(sel.after.traces.value[c], s, stride)});
      ResidualSpectrum sp{name,
                          {},
                          residual_spectrum(rec.value[c], sel.before.traces.value[c], s),
                          residual_spectrum(rec.value[c], sel.after.traces.value[c], s)};
      const std::size_t n = s.end - s.begin;
      for (std::size_t k = 0; k < sp.before.size(); ++k)
        sp.freq_hz.push_back(static_cast<double>(k) * rec.rate_hz / static_cast<double>(n));
      // Up to 30 Hz: the bands the explainer reasons about.
      std::size_t keep = 0;
      while (keep < sp.freq_hz.size() && sp.freq_hz[keep] <= 30.0) ++keep;
      sp.freq_hz.resize(keep);
      sp.before.resize(keep);
      sp.after.resize(keep);
      e.spectra.push_back(std::move(sp));
    }
  }
  return all;
}

}  // namespace dl::explain

// locate.cpp — windows -> residual band energies -> ranked cells; event estimates -> ROM comparison.
#include "explain/locate.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdarg>
#include <cstdio>
#include <map>
#include <tuple>

#include <unsupported/Eigen/FFT>

namespace dl::explain {

namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr std::array<Band, band_count> all_bands = {Band::slow, Band::body, Band::shuffle, Band::pitch, Band::above};

// The band a frequency falls in, or none (the gaps between bands).
std::optional<Band> band_of(double f_hz) noexcept {
  for (Band b : all_bands) {
    const BandEdges e = band_edges(b);
    if (f_hz >= e.lo_hz && f_hz < e.hi_hz) return b;
  }
  return std::nullopt;
}

}  // namespace

BandEdges band_edges(Band b) noexcept {
  switch (b) {
    case Band::slow:
      return {0.0, 0.8};
    case Band::body:
      return {0.8, 1.5};
    case Band::shuffle:
      return {2.0, 8.0};
    case Band::pitch:
      return {9.0, 13.0};
    case Band::above:
      return {13.0, inf};
  }
  return {nan, nan};
}

std::string_view band_name(Band b) noexcept {
  constexpr std::array<std::string_view, band_count> names = {"slow", "body", "shuffle", "pitch", "above"};
  return names[static_cast<std::size_t>(b)];
}

std::string_view event_class_name(EventClass c) noexcept {
  constexpr std::array<std::string_view, event_class_count> names = {"TI", "TO", "SB", "drive", "coast"};
  return names[static_cast<std::size_t>(c)];
}

std::string_view lockup_name(detect::LockupState s) noexcept {
  switch (s) {
    case detect::LockupState::locked:
      return "locked";
    case detect::LockupState::open:
      return "open";
    case detect::LockupState::unknown:
      break;
  }
  return "unknown";
}

BandEnergy band_energy(std::span<const double> x, double rate_hz) {
  BandEnergy out;
  const std::size_t n = x.size();
  if (n < 2 || !std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); })) {
    out.band.fill(nan);
    out.total = nan;
    return out;
  }
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(n);
  std::vector<double> tapered(n);
  double wsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = 0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(n));
    tapered[i] = w * (x[i] - mean);
    wsum += w;
  }
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, tapered);
  for (std::size_t k = 0; k <= n / 2; ++k) {
    const bool single = k == 0 || (n % 2 == 0 && k == n / 2);  // DC and Nyquist have no mirror bin
    const double p = (single ? 1.0 : 2.0) * std::norm(spectrum[k]) / (wsum * wsum);
    out.total += p;
    if (const auto b = band_of(static_cast<double>(k) * rate_hz / static_cast<double>(n))) {
      out.band[static_cast<std::size_t>(*b)] += p;
    }
  }
  return out;
}

namespace {

struct Window {
  std::int64_t begin = 0;  // grid row; may lie outside the grid (those rows count as missing)
  EventClass cls = EventClass::ti;
  int gear = 0;
  detect::LockupState lockup = detect::LockupState::unknown;
};

EventClass event_class(detect::EventType t) noexcept {
  switch (t) {
    case detect::EventType::ti:
      return EventClass::ti;
    case detect::EventType::to:
      return EventClass::to;
    case detect::EventType::sb:
      break;
  }
  return EventClass::sb;
}

// The replay input's gear and lock-up state at recording time t_ns (its schedules).
std::pair<int, detect::LockupState> input_state(const Replay& r, std::int64_t t_ns) {
  const twin::Scenario& s = r.input.scenario;
  const double t_s = static_cast<double>(t_ns - r.input_origin_ns) * 1e-9;
  int gear = s.gear;
  for (const auto& c : s.gear_schedule) {
    if (c.t_s <= t_s) gear = c.gear;
  }
  detect::LockupState lockup = detect::LockupState::unknown;
  for (const auto& c : s.lockup_schedule) {
    if (c.t_s <= t_s) lockup = c.applied ? detect::LockupState::locked : detect::LockupState::open;
  }
  return {gear, lockup};
}

// Drive and coast segments: the rows outside every event window, cut into `len` long pieces.
void add_segments(const Replay& r, std::size_t len, const std::vector<bool>& in_event, std::vector<Window>& out,
                  Location& loc) {
  const GridTraces& g = r.recorded;
  const std::vector<double>& torque = g[Trace::prop_torque_nm];
  const double period_ns = 1e9 / g.rate_hz;
  std::size_t run = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    run = in_event[i] ? 0 : run + 1;
    if (run < len) continue;
    run = 0;
    const std::size_t begin = i + 1 - len;
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t k = begin; k <= i; ++k) {
      if (std::isfinite(torque[k])) {
        sum += torque[k];
        ++n;
      }
    }
    if (n == 0) {
      ++loc.unclassed_segments;
      continue;
    }
    const auto mid_ns =
        g.t0_ns + static_cast<std::int64_t>((static_cast<double>(begin) + 0.5 * static_cast<double>(len)) * period_ns);
    const auto [gear, lockup] = input_state(r, mid_ns);
    out.push_back({static_cast<std::int64_t>(begin), sum >= 0.0 ? EventClass::drive : EventClass::coast, gear, lockup});
    ++loc.segments;
  }
}

std::vector<Window> make_windows(const Replay& r, std::size_t len, std::int64_t pre_rows, Location& loc) {
  const GridTraces& g = r.recorded;
  const double period_ns = 1e9 / g.rate_hz;
  std::vector<Window> out;
  std::vector<bool> in_event(g.size(), false);
  for (const ReplayEvent& e : r.events) {
    const auto at = static_cast<std::int64_t>(std::llround(static_cast<double>(e.t_ns - g.t0_ns) / period_ns));
    const std::int64_t begin = at - pre_rows;
    out.push_back({begin, event_class(e.type), e.gear, e.lockup});
    ++loc.event_windows;
    const auto lo = std::clamp<std::int64_t>(begin, 0, static_cast<std::int64_t>(g.size()));
    const auto hi =
        std::clamp<std::int64_t>(begin + static_cast<std::int64_t>(len), 0, static_cast<std::int64_t>(g.size()));
    for (std::int64_t i = lo; i < hi; ++i) in_event[static_cast<std::size_t>(i)] = true;
  }
  add_segments(r, len, in_event, out, loc);
  return out;
}

// (channel, class, band, gear, lock-up or -1 pooled) -> summed energy and windows.
using CellKey = std::tuple<std::size_t, std::size_t, std::size_t, int, int>;
struct Sum {
  double energy = 0.0;
  std::size_t windows = 0;
};

// One window of one channel: recorded x and residual r, gaps at the window mean; false if skipped.
bool window_signals(const std::vector<double>& x, const std::vector<double>& y, const Window& w, std::size_t len,
                    double min_fraction, std::vector<double>& xs, std::vector<double>& rs) {
  xs.assign(len, nan);
  rs.assign(len, nan);
  std::size_t n = 0;
  double mx = 0.0, mr = 0.0;
  for (std::size_t k = 0; k < len; ++k) {
    const std::int64_t i = w.begin + static_cast<std::int64_t>(k);
    if (i < 0 || i >= static_cast<std::int64_t>(x.size())) continue;
    const double a = x[static_cast<std::size_t>(i)];
    const double b = y[static_cast<std::size_t>(i)];
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    xs[k] = a;
    rs[k] = a - b;
    mx += a;
    mr += a - b;
    ++n;
  }
  if (n < 2 || static_cast<double>(n) < min_fraction * static_cast<double>(len)) return false;
  mx /= static_cast<double>(n);
  mr /= static_cast<double>(n);
  for (std::size_t k = 0; k < len; ++k) {
    if (!std::isfinite(xs[k])) {
      xs[k] = mx;
      rs[k] = mr;
    }
  }
  return true;
}

// Into the pooled cell and, with a known gear, the gear and gear x lock-up cells (gear 0 would
// fall into the pooled key twice).
void add_energies(const BandEnergy& e, std::size_t c, const Window& w, double weight, std::map<CellKey, Sum>& sums) {
  const auto cls = static_cast<std::size_t>(w.cls);
  const std::size_t keys = w.gear > 0 ? 3 : 1;
  for (std::size_t b = 0; b < band_count; ++b) {
    const std::array<CellKey, 3> key = {CellKey{c, cls, b, 0, -1}, CellKey{c, cls, b, w.gear, -1},
                                        CellKey{c, cls, b, w.gear, static_cast<int>(w.lockup)}};
    for (std::size_t k = 0; k < keys; ++k) {
      Sum& s = sums[key[k]];
      s.energy += weight * e.band[b];
      ++s.windows;
    }
  }
}

double median(std::vector<double> v) {
  if (v.empty()) return nan;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

bool is_segment(EventClass c) noexcept { return c == EventClass::drive || c == EventClass::coast; }

struct Sums {
  std::map<CellKey, Sum> cells;
  std::array<std::array<std::vector<double>, band_count>, trace_count> segment_energy;  // per window
};

Sums residual_sums(const Replay& r, const std::vector<Window>& windows, std::size_t len, const LocateOptions& o,
                   Location& loc) {
  Sums sums;
  std::vector<double> xs, rs;
  const auto weight = static_cast<double>(len);
  for (std::size_t c = 0; c < trace_count; ++c) {
    ChannelEnergy& ch = loc.channels[c];
    for (const Window& w : windows) {
      if (!window_signals(r.recorded.value[c], r.simulated.value[c], w, len, o.min_finite_fraction, xs, rs)) {
        ++ch.skipped;
        continue;
      }
      ch.signal_energy += weight * band_energy(xs, r.recorded.rate_hz).total;
      ++ch.windows;
      const BandEnergy e = band_energy(rs, r.recorded.rate_hz);
      add_energies(e, c, w, weight, sums.cells);
      for (std::size_t b = 0; b < band_count && is_segment(w.cls); ++b)
        sums.segment_energy[c][b].push_back(weight * e.band[b]);
    }
  }
  return sums;
}

// The noise floor per channel and band: the median residual energy of a steady segment's window
// (the recording's sensor noise is in the residual, the noise-free simulation has none of it).
void noise_floor(const Sums& sums, Location& loc) {
  for (std::size_t c = 0; c < trace_count; ++c) {
    loc.channels[c].floor_windows = sums.segment_energy[c][0].size();
    for (std::size_t b = 0; b < band_count; ++b) {
      const double m = median(sums.segment_energy[c][b]);
      loc.channels[c].noise_floor[b] = std::isfinite(m) ? m : 0.0;
    }
  }
}

std::vector<Cell> ranked_cells(const std::map<CellKey, Sum>& sums, const Location& loc) {
  std::vector<Cell> cells;
  double pooled_total = 0.0;
  for (const auto& [key, s] : sums) {
    const auto [c, cls, b, gear, lock] = key;
    const ChannelEnergy& ch = loc.channels[c];
    if (!(ch.signal_energy > 0.0) || !std::isfinite(s.energy)) continue;  // a flat or absent channel
    const double floor = ch.noise_floor[b] * static_cast<double>(s.windows);
    Cell cell{static_cast<Trace>(c),
              static_cast<EventClass>(cls),
              static_cast<Band>(b),
              gear,
              std::nullopt,
              s.energy / ch.signal_energy,
              std::max(0.0, s.energy - floor) / ch.signal_energy,
              0.0,
              s.windows};
    if (lock >= 0) cell.lockup = static_cast<detect::LockupState>(lock);
    if (cell.pooled()) pooled_total += cell.excess;
    cells.push_back(cell);
  }
  for (Cell& cell : cells) cell.share = pooled_total > 0.0 ? cell.excess / pooled_total : 0.0;
  std::stable_sort(cells.begin(), cells.end(), [](const Cell& a, const Cell& b) {
    if (a.pooled() != b.pooled()) return a.pooled();
    return a.excess > b.excess;
  });
  return cells;
}

RomStat rom_stat(const std::vector<double>& recorded, const std::vector<double>& simulated) {
  RomStat s;
  s.recorded_count = recorded.size();
  s.simulated_count = simulated.size();
  s.recorded = median(recorded);
  s.simulated = median(simulated);
  if (std::abs(s.recorded) > 0.0) s.rel_diff = (s.simulated - s.recorded) / std::abs(s.recorded);
  return s;
}

// (type, gear, lock-up or -1 pooled) -> accepted estimates of the recording [0] and simulation [1].
using RomKey = std::tuple<int, int, int>;
struct RomValues {
  std::array<std::vector<double>, 2> hz, zeta, lash;
};

void add_rom_events(const std::vector<ReplayEvent>& events, std::size_t side, std::map<RomKey, RomValues>& out) {
  for (const ReplayEvent& e : events) {
    if (e.type == detect::EventType::sb) continue;
    for (const RomKey& key : {RomKey{static_cast<int>(e.type), e.gear, -1},
                              RomKey{static_cast<int>(e.type), e.gear, static_cast<int>(e.lockup)}}) {
      RomValues& v = out[key];
      if (std::isfinite(e.shuffle_hz)) v.hz[side].push_back(e.shuffle_hz);
      if (std::isfinite(e.shuffle_zeta)) v.zeta[side].push_back(e.shuffle_zeta);
      if (std::isfinite(e.lash_deg)) v.lash[side].push_back(e.lash_deg);
    }
  }
}

}  // namespace

std::vector<RomCompare> rom_compare(const Replay& replay) {
  std::map<RomKey, RomValues> values;
  add_rom_events(replay.events, 0, values);
  add_rom_events(replay.simulated_events, 1, values);
  std::vector<RomCompare> out;
  for (const auto& [key, v] : values) {
    const auto [type, gear, lock] = key;
    RomCompare c{static_cast<detect::EventType>(type),
                 gear,
                 std::nullopt,
                 rom_stat(v.hz[0], v.hz[1]),
                 rom_stat(v.zeta[0], v.zeta[1]),
                 rom_stat(v.lash[0], v.lash[1])};
    if (lock >= 0) c.lockup = static_cast<detect::LockupState>(lock);
    out.push_back(c);
  }
  return out;
}

namespace {

// printf into a std::string (fmt is not among this stage's dependencies).
__attribute__((format(printf, 1, 2))) std::string format(const char* spec, ...) {
  std::array<char, 512> buf{};
  std::va_list args;
  va_start(args, spec);
  const int n = std::vsnprintf(buf.data(), buf.size(), spec, args);
  va_end(args);
  return std::string(buf.data(), static_cast<std::size_t>(std::clamp(n, 0, static_cast<int>(buf.size()) - 1)));
}

std::string cell_place(const Cell& c) {
  const bool event = c.event == EventClass::ti || c.event == EventClass::to || c.event == EventClass::sb;
  return format("%s %s, %s band", event_class_name(c.event).data(), event ? "events" : "segments",
                band_name(c.band).data());
}

// "TO events, shuffle band, tis_rpm/tos_rpm: 71 % of residual energy": the top pooled cell with
// every channel of its class and band holding at least half its share.
std::string where_sentence(const std::vector<Cell>& cells) {
  const Cell& top = cells.front();
  std::string channels;
  double share = 0.0;
  for (const Cell& c : cells) {
    if (!c.pooled() || c.event != top.event || c.band != top.band || c.share < 0.5 * top.share) continue;
    channels += (channels.empty() ? "" : "/") + std::string(trace_name(c.channel));
    share += c.share;
  }
  std::string s = format("%s, %s: %.0f %% of residual energy (%.2g of its signal energy above the noise floor)",
                         cell_place(top).c_str(), channels.c_str(), 100.0 * share, top.excess);
  if (top.band == Band::slow) s += " (the slow band is the open-loop replay's drift, not a dynamic mismatch)";
  return s;
}

// The ROM sentence for the gear with the most recorded TO and TI shuffle estimates (lock-up pooled).
std::string rom_sentence(const std::vector<RomCompare>& rom, double agree_rel) {
  std::map<int, std::array<const RomCompare*, 2>> by_gear;
  for (const RomCompare& c : rom) {
    if (!c.lockup && c.shuffle_hz.recorded_count > 0 && c.shuffle_hz.simulated_count > 0)
      by_gear[c.gear][c.type == detect::EventType::to ? 0 : 1] = &c;
  }
  const std::array<const RomCompare*, 2>* best = nullptr;
  std::size_t best_n = 0;
  for (const auto& [gear, pair] : by_gear) {
    std::size_t n = 0;
    for (const RomCompare* c : pair) n += c ? c->shuffle_hz.recorded_count : 0;
    if (n > best_n) {
      best_n = n;
      best = &pair;
    }
  }
  if (!best) return "no shuffle estimate on both the recording and the simulation to compare";
  std::string s;
  for (const RomCompare* c : *best) {
    if (!c) continue;
    const char* type = c->type == detect::EventType::to ? "TO" : "TI";
    s += s.empty() ? "" : ", ";
    if (std::abs(c->shuffle_hz.rel_diff) <= agree_rel) {
      s += format("%s agrees within %.1f %%", type, 100.0 * agree_rel);
    } else {
      s += format("recorded %s shuffle %.2f Hz vs simulated %.2f Hz (%+.1f %%)", type, c->shuffle_hz.recorded,
                  c->shuffle_hz.simulated, 100.0 * c->shuffle_hz.rel_diff);
    }
  }
  return format("gear %d: %s", (*best)[0] ? (*best)[0]->gear : (*best)[1]->gear, s.c_str());
}

}  // namespace

Location locate(const Replay& replay, const LocateOptions& options) {
  Location loc;
  const GridTraces& g = replay.recorded;
  const auto len = static_cast<std::size_t>(std::lround((options.window.pre_s + options.window.post_s) * g.rate_hz));
  if (g.size() < 2 || !(g.rate_hz > 0.0) || replay.simulated.size() != g.size() || len < 8) {
    loc.summary = "nothing located: the replay has no comparable grid";
    loc.rom = rom_compare(replay);
    return loc;
  }
  const std::vector<Window> windows = make_windows(replay, len, std::llround(options.window.pre_s * g.rate_hz), loc);
  const Sums sums = residual_sums(replay, windows, len, options, loc);
  noise_floor(sums, loc);
  loc.cells = ranked_cells(sums.cells, loc);
  loc.rom = rom_compare(replay);
  if (loc.cells.empty() || !(loc.cells.front().share > 0.0)) {
    loc.summary = format(
        "nothing located: no window with comparable channels (%zu event windows, %zu segments, "
        "%zu unclassed)",
        loc.event_windows, loc.segments, loc.unclassed_segments);
    return loc;
  }
  loc.summary = where_sentence(loc.cells) + "; " + rom_sentence(loc.rom, options.agree_rel);
  if (loc.channels[index(loc.cells.front().channel)].floor_windows == 0)
    loc.summary += " (no steady segment outside the events for a noise floor: the shares include sensor noise)";
  return loc;
}

namespace {

nlohmann::ordered_json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr; }

nlohmann::ordered_json rom_stat_json(const RomStat& s) {
  return {{"recorded", finite_or_null(s.recorded)},
          {"simulated", finite_or_null(s.simulated)},
          {"rel_diff", finite_or_null(s.rel_diff)},
          {"recorded_count", s.recorded_count},
          {"simulated_count", s.simulated_count}};
}

}  // namespace

nlohmann::ordered_json located_json(const Location& location) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const Cell& c : location.cells) {
    if (!c.pooled()) continue;
    out.push_back({{"channel", trace_name(c.channel)},
                   {"event", event_class_name(c.event)},
                   {"band", band_name(c.band)},
                   {"share", c.share}});
  }
  return out;
}

nlohmann::ordered_json located_detail_json(const Location& location) {
  nlohmann::ordered_json pooled = nlohmann::ordered_json::array();
  nlohmann::ordered_json split = nlohmann::ordered_json::array();
  for (const Cell& c : location.cells) {
    if (c.pooled()) {
      pooled.push_back({{"channel", trace_name(c.channel)},
                        {"event", event_class_name(c.event)},
                        {"band", band_name(c.band)},
                        {"value", c.value},
                        {"excess", c.excess},
                        {"share", c.share},
                        {"windows", c.windows}});
      continue;
    }
    split.push_back({{"channel", trace_name(c.channel)},
                     {"event", event_class_name(c.event)},
                     {"band", band_name(c.band)},
                     {"gear", c.gear},
                     {"lockup", c.lockup ? nlohmann::ordered_json(lockup_name(*c.lockup)) : nullptr},
                     {"value", c.value},
                     {"excess", c.excess},
                     {"share", c.share},
                     {"windows", c.windows}});
  }
  nlohmann::ordered_json channels = nlohmann::ordered_json::array();
  for (std::size_t t = 0; t < trace_count; ++t) {
    const ChannelEnergy& e = location.channels[t];
    channels.push_back({{"channel", trace_name(static_cast<Trace>(t))},
                        {"signal_energy", e.signal_energy},
                        {"windows", e.windows},
                        {"noise_floor_windows", e.floor_windows},
                        {"skipped_windows", e.skipped}});
  }
  return {{"summary", location.summary},
          {"event_windows", location.event_windows},
          {"segments", location.segments},
          {"unclassed_segments", location.unclassed_segments},
          {"channels", channels},
          {"pooled", pooled},
          {"split", split}};
}

nlohmann::ordered_json rom_compare_json(const std::vector<RomCompare>& rom) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const RomCompare& c : rom) {
    out.push_back({{"type", detect::to_string(c.type)},
                   {"gear", c.gear},
                   {"lockup", c.lockup ? nlohmann::ordered_json(lockup_name(*c.lockup)) : nullptr},
                   {"shuffle_hz", rom_stat_json(c.shuffle_hz)},
                   {"shuffle_zeta", rom_stat_json(c.shuffle_zeta)},
                   {"lash_deg", rom_stat_json(c.lash_deg)}});
  }
  return out;
}

}  // namespace dl::explain

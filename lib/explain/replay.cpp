// replay.cpp — recording -> grid rows -> twin input -> simulated recording -> grid rows -> traces.
#include "explain/replay.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include "can/candump.hpp"
#include "can/codec.hpp"
#include "detect/projection.hpp"
#include "dsp/iso2631.hpp"
#include "explain/twin_side.hpp"
#include "pipeline/pipeline.hpp"
#include "twin/recorder.hpp"

namespace dl::explain {

namespace {

using dsp::Channel;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// Every dsp channel of one run on the grid, NaN where a row had it invalid (or no row came).
struct ChannelGrid {
  std::int64_t t0_ns = 0;
  double period_ns = 0.0;
  bool have_origin = false;
  std::array<std::vector<double>, dsp::channel_count> value;

  [[nodiscard]] std::size_t size() const noexcept { return value[0].size(); }
  [[nodiscard]] const std::vector<double>& operator[](Channel c) const noexcept { return value[dsp::index(c)]; }
  [[nodiscard]] double t_s(std::size_t i, std::int64_t origin_ns) const noexcept {
    return (static_cast<double>(t0_ns - origin_ns) + static_cast<double>(i) * period_ns) * 1e-9;
  }
  // Rows before the origin, or behind the last one (a clock jump backwards), are left out.
  void add(const dsp::GridRow& row) {
    if (!have_origin) {
      t0_ns = row.t_ns;
      have_origin = true;
    }
    const double k = std::round(static_cast<double>(row.t_ns - t0_ns) / period_ns);
    if (k < static_cast<double>(size())) return;
    const auto at = static_cast<std::size_t>(k);
    for (auto& v : value) v.resize(at, nan);
    for (std::size_t c = 0; c < dsp::channel_count; ++c) {
      const auto ch = static_cast<Channel>(c);
      value[c].push_back(row.valid(ch) ? row[ch] : nan);
    }
  }
  void resize(std::size_t n) {
    for (auto& v : value) v.resize(n, nan);
  }
};

// The pipeline's observer must not throw: out of memory while growing the grid ends the (offline)
// process, as any allocation failure of the tool would.
void on_row(void* context, const dsp::GridRow& row) noexcept { static_cast<ChannelGrid*>(context)->add(row); }

ReplayEvent replay_event(const pipeline::EventResult& r) {
  ReplayEvent e{r.event.type, r.event.t_ns, r.event.gear, r.event.decay_lockup};
  if (r.shuffle_run && r.shuffle.ok()) {
    e.shuffle_hz = r.shuffle.freq_hz;
    e.shuffle_zeta = r.shuffle.zeta;
  }
  if (r.lash_run && r.lash.ok()) e.lash_deg = r.lash.lash_deg;
  return e;
}

using FrameFeed = std::function<void(const std::function<void(const can::CanFrame&)>&)>;

struct PipelineRun {
  std::int64_t first_frame_ns = 0;
  std::uint64_t frames = 0;
  std::vector<ReplayEvent> events;
  std::map<std::uint64_t, std::int64_t> first_ns;  // per id (bit 32: extended): its first frame
};

// Runs the analyzer's pipeline over the frames `feed` produces, every grid row into `grid`.
PipelineRun read_grid(const can::Codec& codec, const pipeline::PipelineConfig& config, const FrameFeed& feed,
                      ChannelGrid& grid) {
  pipeline::Pipeline p(codec, config);
  grid.period_ns = 1e9 / config.bank.grid_rate_hz;
  p.set_grid_row_observer(&on_row, &grid);
  PipelineRun run;
  const auto drain = [&] {
    pipeline::EventResult r;
    while (p.pop_event(r)) run.events.push_back(replay_event(r));
  };
  feed([&](const can::CanFrame& f) {
    run.first_ns.try_emplace(f.id | (f.is_extended() ? 1ULL << 32 : 0ULL), f.timestamp_ns);
    p.push(f);
    drain();
  });
  p.finish();
  drain();
  run.first_frame_ns = p.first_frame_ns();
  run.frames = p.diagnostics().frames;
  return run;
}

// The first finite value of `v`, or NaN.
double first_finite(const std::vector<double>& v) {
  const auto it = std::find_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  return it == v.end() ? nan : *it;
}

// Recorded torque request (Nm) or pedal (fraction) against twin time, read `advance_s` ahead.
twin::ProfileSpec input_profile(const ChannelGrid& g, std::int64_t origin_ns, bool torque, double advance_s) {
  twin::ProfileSpec p;
  p.torque = p.request = torque;
  const std::vector<double>& v = g[torque ? Channel::engine_torque_nm : Channel::pedal_pct];
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) continue;
    p.t_s.push_back(g.t_s(i, origin_ns) - advance_s);
    p.value.push_back(torque ? v[i] : std::clamp(v[i] / 100.0, 0.0, 1.0));
  }
  return p;
}

// Gear and lock-up schedules: a change wherever the recorded channel changes.
void input_schedules(const ChannelGrid& g, std::int64_t origin_ns, twin::Scenario& s) {
  const std::vector<double>& gear = g[Channel::gear];
  const std::vector<double>& tcc = g[Channel::tcc_locked];
  int last_gear = 0;
  int last_tcc = -1;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double t = std::max(0.0, g.t_s(i, origin_ns));
    const long k = std::isfinite(gear[i]) ? std::lround(gear[i]) : 0;
    if (k >= 1 && k <= config::max_gears && k != last_gear) {  // 0 (neutral, mid-shift): keep the gear
      if (last_gear == 0) {
        s.gear = static_cast<int>(k);
      } else {
        s.gear_schedule.push_back({t, static_cast<int>(k)});
      }
      last_gear = static_cast<int>(k);
    }
    const int applied = std::isfinite(tcc[i]) ? (std::lround(tcc[i]) > 0 ? 1 : 0) : last_tcc;
    if (applied != last_tcc && applied >= 0) {
      if (s.lockup_schedule.empty() || t > s.lockup_schedule.back().t_s) {
        s.lockup_schedule.push_back({t, applied == 1});
      } else {
        s.lockup_schedule.back().applied = applied == 1;
      }
      last_tcc = applied;
    }
  }
}

// A line through the valid samples of the first `span_s`: its value at row 0 and the rms scatter
// about it (the start speed must not hang on one sample: a counted wheel speed's first reading
// covers a partial cycle, and its later ones step by a tooth per cycle).
struct StartLine {
  double at0 = nan;
  double scatter = std::numeric_limits<double>::infinity();
};
StartLine start_line(const std::vector<double>& v, double rate_hz, double scale, double span_s) {
  double n = 0.0, st = 0.0, sv = 0.0, stt = 0.0, stv = 0.0;
  const auto rows = std::min(v.size(), static_cast<std::size_t>(span_s * rate_hz));
  for (std::size_t i = 0; i < rows; ++i) {
    if (!std::isfinite(v[i])) continue;
    const double t = static_cast<double>(i) / rate_hz;
    const double x = scale * v[i];
    n += 1.0;
    st += t;
    sv += x;
    stt += t * t;
    stv += t * x;
  }
  StartLine out;
  const double det = n * stt - st * st;
  if (n < 5.0 || !(det > 0.0)) return out;
  const double slope = (n * stv - st * sv) / det;
  out.at0 = (sv - slope * st) / n;
  double r2 = 0.0;
  for (std::size_t i = 0; i < rows; ++i) {
    if (!std::isfinite(v[i])) continue;
    const double r = scale * v[i] - out.at0 - slope * static_cast<double>(i) / rate_hz;
    r2 += r * r;
  }
  out.scatter = std::sqrt(r2 / n);
  return out;
}

// Vehicle speed at the first row (km/h): the ABS reference (the undriven wheels: no tire slip in
// it), unless it scatters over the first 0.2 s (counted wheel speeds step by a tooth per
// cycle) far more than TOS through the final drive and tire radius, which carries the slip.
double start_speed_kph(const ChannelGrid& g, const pipeline::PipelineConfig& c) {
  const double rate_hz = 1e9 / g.period_ns;
  constexpr double span_s = 0.2;
  const StartLine abs = start_line(g[Channel::vehicle_speed_kph], rate_hz, 1.0, span_s);
  const double fd = c.detector.ratios.final_drive;
  const double tos_kph = fd > 0.0 && c.tire_radius_m > 0.0 ? (2.0 * M_PI / 60.0) * c.tire_radius_m * 3.6 / fd : 0.0;
  const StartLine tos = tos_kph > 0.0 ? start_line(g[Channel::toss_rpm], rate_hz, tos_kph, span_s) : StartLine{};
  constexpr double rough_kph = 0.3;
  return abs.scatter > std::max(4.0 * tos.scatter, rough_kph) && std::isfinite(tos.at0) ? tos.at0 : abs.at0;
}

// The recording's inputs as a twin scenario over `vehicle`, its sensors noise-free.
twin::ScenarioRun build_input(const ChannelGrid& g, const PipelineRun& rec, const pipeline::AnalyzerConfig& analyzer,
                              const twin::VehicleParams& vehicle, const std::string& origin, double advance_s,
                              const ReplayOptions& options) {
  const pipeline::PipelineConfig& c = analyzer.pipeline;
  const bool torque = c.channels[dsp::index(Channel::engine_torque_nm)].has_value();
  twin::ScenarioRun run{twin::Scenario{}, vehicle, {}};
  twin::Scenario& s = run.scenario;
  s.name = "replay";
  s.origin = origin;
  s.seed = options.seed;
  s.profile = input_profile(g, rec.first_frame_ns, torque, advance_s);
  if (s.profile->t_s.size() < 2) throw std::runtime_error(origin + ": replay: no valid engine torque or pedal samples");
  input_schedules(g, rec.first_frame_ns, s);
  if (s.gear_schedule.empty() && !std::isfinite(first_finite(g[Channel::gear])))
    throw std::runtime_error(origin + ": replay: no valid gear samples (the replay needs channels.gear)");
  s.start_speed_kph = start_speed_kph(g, c);
  if (!(s.start_speed_kph >= 1.0))
    throw std::runtime_error(origin +
                             ": replay: the recording starts at rest or without a vehicle speed; not replayed");
  const double mode = first_finite(g[Channel::drive_mode]);
  s.calibration = mode == 1.0 ? twin::CalibrationKind::sport : twin::CalibrationKind::normal;
  s.duration_s = g.t_s(g.size() - 1, rec.first_frame_ns) + options.tail_s;
  twin::SensorsSection& sn = run.params.sensors;  // the expected measurement: no noise, no tooth errors
  sn.prop_torque_noise_nm = sn.seat_accel_noise_mps2 = sn.long_accel_noise_mps2 = 0.0;
  sn.engine_pitch_error_rms = sn.tis_pitch_error_rms = sn.tos_pitch_error_rms = 0.0;
  sn.diff_pitch_error_rms = sn.wheel_pitch_error_rms = 0.0;
  return run;
}

// The input channel's message cycle (the DBC's GenMsgCycleTime), or 0 when the DBC gives none.
double input_cycle_s(const pipeline::PipelineConfig& c) {
  const bool torque = c.channels[dsp::index(Channel::engine_torque_nm)].has_value();
  return c.bank.channel[dsp::index(torque ? Channel::engine_torque_nm : Channel::pedal_pct)].nominal_cycle_s;
}

// The compared traces from one run's grid, speeds onto the TIS plane with that run's gear.
GridTraces project(const ChannelGrid& g, const detect::DrivelineRatios& ratios) {
  GridTraces t;
  t.t0_ns = g.t0_ns;
  t.rate_hz = 1e9 / g.period_ns;
  for (auto& v : t.value) v.assign(g.size(), nan);
  for (std::size_t i = 0; i < g.size(); ++i) {
    const double gear = g[Channel::gear][i];
    const detect::TisScale k = detect::tis_scale(ratios, std::isfinite(gear) ? static_cast<int>(std::lround(gear)) : 0);
    const double tos = k.valid() ? k.tos : nan;
    const double road = k.valid() ? k.road : nan;
    const double rl = g[Channel::wheel_rl_rpm][i];
    const double rr = g[Channel::wheel_rr_rpm][i];
    const double wheel = std::isfinite(rl) && std::isfinite(rr) ? 0.5 * (rl + rr) : (std::isfinite(rl) ? rl : rr);
    t.value[index(Trace::tis_rpm)][i] = g[Channel::tiss_rpm][i];
    t.value[index(Trace::tos_rpm)][i] = g[Channel::toss_rpm][i] * tos;
    t.value[index(Trace::diff_rpm)][i] = g[Channel::diff_speed_rpm][i] * road;
    t.value[index(Trace::wheel_rpm)][i] = wheel * road;
    t.value[index(Trace::engine_rpm)][i] = g[Channel::engine_speed_rpm][i];
    t.value[index(Trace::prop_torque_nm)][i] = g[Channel::prop_torque_nm][i];
    t.value[index(Trace::seat_accel_mps2)][i] = g[Channel::seat_accel_x_g][i] * dsp::standard_gravity_mps2;
  }
  return t;
}

struct Recorded {
  ChannelGrid grid;
  PipelineRun run;
};

// What the input alignment minimises: the speeds' and the prop torque's NRMSE^2 over the events.
double misfit(const Replay& r) {
  const auto fit = fit_over_events(r);
  double sum = 0.0;
  for (Trace t : {Trace::tis_rpm, Trace::tos_rpm, Trace::prop_torque_nm}) {
    if (fit[index(t)].samples > 0) sum += fit[index(t)].nrmse * fit[index(t)].nrmse;
  }
  return sum;
}

}  // namespace

std::string_view trace_name(Trace t) noexcept {
  switch (t) {
    case Trace::tis_rpm:
      return "tis_rpm";
    case Trace::tos_rpm:
      return "tos_rpm";
    case Trace::diff_rpm:
      return "diff_rpm";
    case Trace::wheel_rpm:
      return "wheel_rpm";
    case Trace::engine_rpm:
      return "engine_rpm";
    case Trace::prop_torque_nm:
      return "prop_torque_nm";
    case Trace::seat_accel_mps2:
      return "seat_accel_mps2";
  }
  return "?";
}

namespace {

// The recording's own configuration when the twin can write its DBC, else the twin side.
pipeline::AnalyzerConfig simulation_config(const pipeline::AnalyzerConfig& a, const ReplayOptions& o,
                                           const std::string& origin, bool& foreign) {
  const std::vector<std::string> missing = missing_twin_signals(a.dbc, o.twin_sensors);
  foreign = !missing.empty();
  if (!foreign) return a;
  if (o.twin_dbc_path.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw std::runtime_error(origin + ": replay: " + a.dbc_path + " is not the twin's DBC (it carries no " + list +
                             "): the twin's simulation needs the twin's own DBC to be written in (dbc/vehicle.dbc)");
  }
  return twin_side_config(a, o.twin_dbc_path, o.twin_sensors);
}

}  // namespace

struct Replayer::State {
  State(const pipeline::AnalyzerConfig& a, const ReplayOptions& o, std::string name)
      : analyzer(a),
        codec(analyzer.dbc),
        sim_analyzer(simulation_config(a, o, name, foreign)),
        sim_codec(sim_analyzer.dbc),
        options(o),
        origin(std::move(name)) {}
  pipeline::AnalyzerConfig analyzer;
  can::Codec codec;
  bool foreign = false;  // declared before sim_analyzer: simulation_config sets it
  pipeline::AnalyzerConfig sim_analyzer;
  can::Codec sim_codec;
  ReplayOptions options;
  std::string origin;
  Recorded rec;
  GridTraces recorded;
  // The recording's bus slots as the twin's messages: each simulated value is sampled when the
  // recorded one was, so the two sides' resampling errors match instead of adding up.
  std::vector<twin::FirstFrame> bus_slots;
};

namespace {

// The first frame of every recorded message, as an id of the simulation's DBC: the same id when
// the twin writes the recording's DBC; else through the channels, the twin message carrying a
// channel takes the slot of the recorded message carrying it (the first channel's, when several).
std::vector<twin::FirstFrame> bus_slots(const Replayer::State& st) {
  std::vector<twin::FirstFrame> out;
  const auto at_s = [&](std::int64_t t_ns) { return static_cast<double>(t_ns - st.rec.run.first_frame_ns) * 1e-9; };
  if (!st.foreign) {
    for (const auto& [key, t_ns] : st.rec.run.first_ns)
      out.push_back({static_cast<std::uint32_t>(key), (key >> 32) != 0, at_s(t_ns)});
    return out;
  }
  for (std::size_t c = 0; c < dsp::channel_count; ++c) {
    const auto& rb = st.analyzer.pipeline.channels[c];
    const auto& sb = st.sim_analyzer.pipeline.channels[c];
    if (!rb || !sb) continue;
    const can::Message* rm = st.analyzer.dbc.find_message(rb->message);
    const can::Message* sm = st.sim_analyzer.dbc.find_message(sb->message);
    if (rm == nullptr || sm == nullptr) continue;
    const auto it = st.rec.run.first_ns.find(rm->id | (rm->extended ? 1ULL << 32 : 0ULL));
    if (it == st.rec.run.first_ns.end()) continue;
    const bool taken = std::any_of(out.begin(), out.end(), [&](const twin::FirstFrame& f) {
      return f.id == sm->id && f.extended == sm->extended;
    });
    if (!taken) out.push_back({sm->id, sm->extended, at_s(it->second)});
  }
  return out;
}

Replayer::State* read_state(const FrameFeed& feed, const std::string& origin, const pipeline::AnalyzerConfig& analyzer,
                            const ReplayOptions& options) {
  auto st = std::make_unique<Replayer::State>(analyzer, options, origin);
  st->rec.run = read_grid(st->codec, analyzer.pipeline, feed, st->rec.grid);
  if (st->rec.grid.size() < 2) throw std::runtime_error(origin + ": replay: the recording gave no analysis grid rows");
  st->recorded = project(st->rec.grid, analyzer.pipeline.detector.ratios);
  st->bus_slots = bus_slots(*st);
  return st.release();
}

}  // namespace

Replayer Replayer::from_frames(std::span<const can::CanFrame> frames, const std::string& origin,
                               const pipeline::AnalyzerConfig& analyzer, const ReplayOptions& options) {
  return Replayer(std::shared_ptr<const State>(read_state(
      [&](const auto& sink) {
        for (const can::CanFrame& f : frames) sink(f);
      },
      origin, analyzer, options)));
}

Replayer Replayer::from_log(const std::string& log_path, const pipeline::AnalyzerConfig& analyzer,
                            const ReplayOptions& options) {
  can::CandumpReader reader(log_path);
  std::shared_ptr<const State> st(read_state(
      [&](const auto& sink) {
        can::CanFrame f;
        while (reader.next(f)) sink(f);
      },
      log_path, analyzer, options));
  if (reader.error_count() > 0 && !reader.diagnostics().empty()) {
    throw std::runtime_error(reader.diagnostics().front().to_string() + " (" + std::to_string(reader.error_count()) +
                             " bad lines; the replay needs the whole log)");
  }
  return Replayer(std::move(st));
}

double Replayer::input_cycle_s() const noexcept { return explain::input_cycle_s(state_->analyzer.pipeline); }
const GridTraces& Replayer::recorded() const noexcept { return state_->recorded; }
const std::vector<ReplayEvent>& Replayer::events() const noexcept { return state_->rec.run.events; }
const std::string& Replayer::origin() const noexcept { return state_->origin; }
const pipeline::AnalyzerConfig& Replayer::analyzer() const noexcept { return state_->analyzer; }
const pipeline::AnalyzerConfig& Replayer::simulation_side() const noexcept { return state_->sim_analyzer; }
bool Replayer::foreign_dbc() const noexcept { return state_->foreign; }

twin::ScenarioRun Replayer::input(const twin::VehicleParams& vehicle, double advance_s, double grade_pct) const {
  twin::ScenarioRun run = build_input(state_->rec.grid, state_->rec.run, state_->analyzer, vehicle, state_->origin,
                                      advance_s, state_->options);
  if (grade_pct != 0.0) run.scenario.grade = twin::GradeSpec{false, {0.0}, {grade_pct}};
  return run;
}

Simulation Replayer::simulate(const twin::VehicleParams& vehicle, double advance_s, double grade_pct,
                              bool with_events) const {
  return simulate(input(vehicle, advance_s, grade_pct), with_events);
}

Simulation Replayer::simulate(const twin::ScenarioRun& run, bool with_events) const {
  const State& st = *state_;
  twin::RecorderOptions ro{static_cast<double>(st.rec.run.first_frame_ns) * 1e-9, st.bus_slots};
  twin::Recorder recorder(run, st.sim_analyzer.dbc, ro);
  ChannelGrid sim_grid;
  sim_grid.t0_ns = st.rec.grid.t0_ns;  // the recording's grid, tick for tick
  sim_grid.have_origin = true;
  // A torque request drives the twin with its pedal at rest, so the simulated recording's pedal
  // triggers nothing: its events come from the torque trigger (as for a recording without a pedal).
  pipeline::PipelineConfig sim_config = st.sim_analyzer.pipeline;
  if (run.scenario.profile && run.scenario.profile->request)
    sim_config.channels[dsp::index(Channel::pedal_pct)].reset();
  // With the torque trigger at the top of its range nothing triggers (no passenger-car or pickup
  // engine reaches 2000 Nm), so no estimator runs: a third of a replay's time, and the compared
  // traces do not need them.
  if (!with_events) {
    sim_config.channels[dsp::index(Channel::pedal_pct)].reset();
    sim_config.detector.torque_on_nm = 2000.0;
    sim_config.detector.torque_off_nm = 1999.0;
  }
  const PipelineRun sim = read_grid(
      st.sim_codec, sim_config, [&](const auto& sink) { (void)recorder.run(sink); }, sim_grid);
  sim_grid.resize(st.rec.grid.size());
  Simulation out;
  out.frames = sim.frames;
  out.events = sim.events;
  out.traces = project(sim_grid, st.analyzer.pipeline.detector.ratios);
  return out;
}

namespace {

// `base` (the recording's side) completed by one simulation with the input read `advance_s` ahead.
Replay replay_at(const Replayer& r, const twin::VehicleParams& vehicle, double advance_s, Replay base) {
  base.input = r.input(vehicle, advance_s);
  Simulation sim = r.simulate(base.input);
  base.torque_input = base.input.scenario.profile->request;
  base.input_advance_s = advance_s;
  base.simulated = std::move(sim.traces);
  base.simulated_events = std::move(sim.events);
  base.simulated_frames = sim.frames;
  return base;
}

// The input's sampling phase (see the note), fitted: the advance in [0, one input cycle] with the
// least misfit, from five replays a quarter cycle apart and the vertex of a parabola through the
// best three. Bounded to one cycle, so it cannot stand in for a longer torque delay.
Replay fit_advance(const Replayer& r, const twin::VehicleParams& vehicle, const Replay& base) {
  const double cycle = input_cycle_s(r.analyzer().pipeline);
  const auto run_at = [&](double advance_s) {
    Replay out = replay_at(r, vehicle, advance_s, base);
    out.input_advance_fitted = true;
    return out;
  };
  std::array<double, 5> cost{};
  std::size_t best = 0;
  Replay best_run = base;
  for (std::size_t k = 0; k < cost.size(); ++k) {
    Replay out = run_at(cycle * static_cast<double>(k) / 4.0);
    cost[k] = misfit(out);
    if (k == 0 || cost[k] < cost[best]) {
      best = k;
      best_run = std::move(out);
    }
  }
  if (best == 0 || best + 1 == cost.size()) return best_run;
  const double curvature = cost[best - 1] - 2.0 * cost[best] + cost[best + 1];
  if (!(curvature > 0.0)) return best_run;
  const double shift = 0.5 * (cost[best - 1] - cost[best + 1]) / curvature;  // in quarter cycles, |shift| <= 0.5
  Replay out = run_at(cycle * (static_cast<double>(best) + shift) / 4.0);
  return misfit(out) < cost[best] ? out : best_run;
}

}  // namespace

Replay Replayer::replay(const twin::VehicleParams& vehicle) const {
  const State& st = *state_;
  Replay out;
  out.events = st.rec.run.events;
  out.recorded_frames = st.rec.run.frames;
  out.input_origin_ns = st.rec.run.first_frame_ns;
  out.recorded = st.recorded;
  const double cycle = input_cycle_s();
  const ReplayOptions& o = st.options;
  if (o.input_advance_s || !o.fit_input_advance || out.events.empty() || !(cycle > 0.0)) {
    return replay_at(*this, vehicle, o.input_advance_s.value_or(0.5 * cycle), std::move(out));
  }
  return fit_advance(*this, vehicle, out);
}

Replay replay_frames(std::span<const can::CanFrame> frames, const std::string& origin,
                     const pipeline::AnalyzerConfig& analyzer, const twin::VehicleParams& vehicle,
                     const ReplayOptions& options) {
  return Replayer::from_frames(frames, origin, analyzer, options).replay(vehicle);
}

Replay replay_log(const std::string& log_path, const pipeline::AnalyzerConfig& analyzer,
                  const twin::VehicleParams& vehicle, const ReplayOptions& options) {
  return Replayer::from_log(log_path, analyzer, options).replay(vehicle);
}

}  // namespace dl::explain

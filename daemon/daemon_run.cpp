// daemon_run.cpp — see daemon_run.hpp for the design note.
#include "daemon/daemon_run.hpp"

#include <sys/resource.h>
#include <systemd/sd-daemon.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include "can/codec.hpp"
#include "daemon/daemon_log.hpp"
#include "daemon/frame_output.hpp"
#include "daemon/replay_reader.hpp"
#include "daemon/rom_publisher.hpp"
#include "daemon/socketcan_reader.hpp"
#include "daemon/state_keeper.hpp"
#include "pipeline/pipeline.hpp"
#include "pipeline/pipeline_json.hpp"
#include "pipeline/pipeline_warnings.hpp"
#include "rt/doorbell.hpp"
#include "run_observers.hpp"
#include "run_report.hpp"

namespace dl::daemon {
namespace {

std::atomic<bool> stop_flag{false};
std::atomic<bool> reload_flag{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_signal(int sig) {
  if (sig == SIGHUP) {
    reload_flag.store(true, std::memory_order_relaxed);
  } else {
    stop_flag.store(true, std::memory_order_relaxed);
  }
}

double wall_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// A short text formatted into a fixed buffer: the per-event lines allocate nothing (a longer text
// is cut, never grown).
struct Text {
  std::array<char, 96> c{};
  std::size_t n = 0;
  [[nodiscard]] std::string_view view() const noexcept { return {c.data(), n}; }
};
template <class... A>
Text text(fmt::format_string<A...> f, A&&... a) {
  Text t;
  t.n = std::min(fmt::format_to_n(t.c.data(), t.c.size(), f, std::forward<A>(a)...).size, t.c.size());
  return t;
}

Text metric0(const detect::Metric& m) { return m.valid ? text("{:.0f}", m.value) : text("-"); }
Text metric3(const detect::Metric& m) { return m.valid ? text("{:.3f}", m.value) : text("-"); }

// One line per event, everything an engineer watching a road test wants at a glance.
void log_event(const pipeline::EventResult& r, std::int64_t origin_ns) {
  const detect::Event& e = r.event;
  Text shuffle = text("shuffle -");
  if (r.shuffle_run)
    shuffle = r.shuffle.ok() ? text("shuffle {:.3f} Hz zeta {:.3f}", r.shuffle.freq_hz, r.shuffle.zeta)
                             : text("shuffle {}", estimate::to_string(r.shuffle.status));
  Text lash;
  if (r.lash_run)
    lash = r.lash.ok() ? text(", lash {:.2f} +- {:.2f} deg", r.lash.lash_deg, r.lash.lash_sigma_deg)
                       : text(", lash {}", estimate::to_string(r.lash.status));
  spdlog::info("event #{} {} gear {} at {:.3f} s: peak {} Nm, ramp {} Nm/s, tcc {} (decay {}), {}{}, vdv {}, pp {} g",
               e.id, detect::to_string(e.type), e.gear, static_cast<double>(e.t_ns - origin_ns) * 1e-9,
               metric0(e.peak_torque_nm).view(), metric0(e.measured_ramp_nm_s).view(), detect::to_string(e.tcc),
               detect::to_string(e.decay_lockup), shuffle.view(), lash.view(),
               r.vdv_valid ? text("{:.3f}", r.vdv).view() : std::string_view("-"), metric3(e.pp_seat_g).view());
}

std::string side(const char* name, const rom::ShuffleParams& s) {
  if (!s.valid) return fmt::format("{} -", name);
  const std::string ci =
      s.freq_ci95_hz.valid ? fmt::format(" [{:.3f}, {:.3f}]", s.freq_ci95_hz.lo, s.freq_ci95_hz.hi) : "";
  return fmt::format("{} {:.3f} Hz{} zeta {:.3f} n {}{}", name, s.freq_hz, ci, s.zeta, s.n,
                     s.converged ? "" : " (not converged)");
}

// The ROM as it stands, one line per gear and lock-up state (the summary at exit).
void log_rom(const rom::RomSnapshot& rom) {
  for (int g = 1; g <= config::max_gears; ++g) {
    const rom::GearParams& p = rom.of(g);
    if (!p.any()) continue;
    std::string lash = "lash -";
    if (p.lash.valid)
      lash = fmt::format("lash {:.2f} deg [{:.2f}, {:.2f}] n {}{}", p.lash.lash_deg, p.lash.lash_ci95_deg.lo,
                         p.lash.lash_ci95_deg.hi, p.lash.n, p.lash.converged ? "" : " (not converged)");
    spdlog::info("rom gear {} locked: {} | {} | {}", g, side("TI", p.ti), side("TO", p.to), lash);
    if (p.ti_open.valid || p.to_open.valid)
      spdlog::info("rom gear {} open:   {} | {}", g, side("TI", p.ti_open), side("TO", p.to_open));
  }
}

pipeline::PipelineConfig with_deferred_fits(pipeline::PipelineConfig c) {
  c.deferred_fits = 8;  // events seconds apart, fits milliseconds long: 8 in flight is ample
  return c;
}

class Processor {
 public:
  Processor(const DaemonConfig& config, const RunOptions& options)
      : config_(config),
        options_(options),
        codec_(config.analyzer.dbc),
        pipeline_(codec_, with_deferred_fits(config.analyzer.pipeline)),
        ring_(config.input.ring_frames),
        started_s_(wall_s()) {
    if (!options.report_path.empty()) start_report();  // before the fit thread touches the pipeline
    // The fits (1-7 ms an event) run here, never on the frame path (pipeline.hpp, deferred_fits).
    fitter_ = std::jthread([this](const std::stop_token& stop) {
      while (!stop.stop_requested()) {
        if (!pipeline_.run_deferred_fit()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
    limiter_.configure(config.log.warnings_per_min);
    if (options.persist && !config.state.path.empty()) {
      state_ = std::make_unique<StateKeeper>(config.state.path,
                                             vehicle_fingerprint(config.analyzer.pipeline.detector.ratios));
      const std::vector<rom::RomEntry> entries = state_->load();
      const std::size_t taken = pipeline_.restore_rom(entries);
      if (!entries.empty()) spdlog::info("state: {} of {} entries taken into the ROM", taken, entries.size());
      if (!entries.empty()) log_rom(pipeline_.rom());
    }
    if (keep_events()) events_.reserve(4096);
    for (const auto& w : pipeline::fallback_warnings(pipeline_)) spdlog::warn("config: {}", w.text);
    if (!options.output_log.empty() || !config.publish.interface.empty()) {
      output_ = std::make_unique<FrameOutput>(options.output_log, config.publish.interface);
      publisher_ = std::make_unique<RomPublisher>(config.publish, *output_);
      spdlog::info("publishing ROM frames ({}) to {}{}{}", config.publish.dbc_path, config.publish.interface,
                   config.publish.interface.empty() || options.output_log.empty() ? "" : " and ", options.output_log);
    } else {
      spdlog::warn("publishing nowhere: no publish.interface and no --output-log");
    }
    period_ns_ = static_cast<std::int64_t>(config.publish.period_s * 1e9);
    if (!options.replay.empty()) {
      replay_ = std::make_unique<ReplayReader>(options.replay, options.rate_x, ring_, doorbell_);
      spdlog::info("replaying {} at {}", fmt::join(options.replay, ", "),
                   options.rate_x > 0 ? fmt::format("{}x recorded pace", options.rate_x) : "full speed (lossless)");
    } else {
      can::SocketCanOptions o;
      o.interface = config.input.interface;
      o.batch = config.input.batch;
      o.receive_buffer_bytes = config.input.receive_buffer_bytes;
      bus_ = std::make_unique<SocketCanReader>(std::move(o), ring_, doorbell_);
      spdlog::info("reading {}", config.input.interface);
    }
  }

  int run() {
    sd_notify(0, "READY=1");
    std::uint64_t watchdog_us = 0;
    if (sd_watchdog_enabled(0, &watchdog_us) <= 0) watchdog_us = 0;
    last_health_s_ = wall_s();
    last_cpu_s_ = cpu_s();
    last_save_s_ = last_health_s_;
    double last_watchdog_s = last_health_s_;
    std::array<can::CanFrame, 256> batch{};
    if (options_.loop_started) options_.loop_started();
    while (!stop_flag.load(std::memory_order_relaxed)) {
      const std::size_t n = ring_.pop_bulk(batch);
      for (std::size_t i = 0; i < n; ++i) push(batch[i]);
      if (n > 0 && options_.slow_consumer_us > 0)
        std::this_thread::sleep_for(std::chrono::microseconds(options_.slow_consumer_us));
      const double now = wall_s();
      if (watchdog_us > 0 && now - last_watchdog_s >= 0.25e-6 * static_cast<double>(watchdog_us)) {
        sd_notify(0, "WATCHDOG=1");
        last_watchdog_s = now;
      }
      if (now - last_watch_s_ >= 0.1) watch_input(now);
      if (now - last_health_s_ >= config_.log.health_period_s) health(now);
      if (state_ != nullptr && now - last_save_s_ >= config_.state.period_s) {
        state_->snapshot();
        last_save_s_ = now;
      }
      if (reload_flag.exchange(false, std::memory_order_relaxed)) reload();
      if (n == 0) {
        if (replay_ != nullptr && replay_->done() && ring_.read_available() == 0) break;
        // done() too: the reader may end (and ring) between the check above and the park.
        doorbell_.wait_for(idle_timeout_ns,
                           [this] { return ring_.read_available() == 0 && (replay_ == nullptr || !replay_->done()); });
      }
    }
    if (options_.loop_ended) options_.loop_ended();
    sd_notify(0, "STOPPING=1");
    return shutdown();
  }

 private:
  void push(const can::CanFrame& f) noexcept {
    pipeline_.push(f);
    data_ns_ = f.timestamp_ns;
    drain();
    if (publisher_ != nullptr && data_ns_ - last_publish_ns_ >= period_ns_) {
      publisher_->tick(pipeline_.rom(), data_ns_);
      last_publish_ns_ = data_ns_;
    }
  }

  void drain() {
    pipeline_.poll();
    pipeline::EventResult r;
    while (pipeline_.pop_event(r)) {
      ++events_seen_;
      log_event(r, pipeline_.first_frame_ns());
      if (state_ != nullptr) {
        if (r.in_rom_shuffle) state_->append(r.rom_shuffle_entry);
        if (r.in_rom_lash) state_->append(r.rom_lash_entry);
      }
      if (publisher_ != nullptr) publisher_->event(r, data_ns_);
      if (keep_events()) events_.push_back(r);
    }
    pipeline::VdvWindowResult w;
    while (pipeline_.pop_window(w)) {
      if (recorder_ != nullptr) recorder_->add_window(w);
    }
    pipeline::FrameNotice notice;
    while (pipeline_.pop_notice(notice)) {
      const auto kind = static_cast<std::size_t>(pipeline::warning_kind(notice.kind));
      if (kind < notices_.size()) ++notices_[kind];
      if (limiter_.allow(kind, wall_s()))
        spdlog::warn("frame {} at {:.6f} s: {}", notice.frame, static_cast<double>(notice.t_ns) * 1e-9,
                     pipeline::describe(notice, codec_));
    }
  }

  // Link losses, reconnects and drops, told as they happen (drops at most once a second).
  void watch_input(double now) {
    last_watch_s_ = now;
    std::uint64_t drops = ring_.dropped();
    if (bus_ != nullptr) {
      const ReaderStats s = bus_->stats();
      if (s.link_downs > seen_.link_downs)
        spdlog::warn("input {}: link down ({} so far); frames are lost until it returns", config_.input.interface,
                     s.link_downs);
      if (s.reconnects > seen_.reconnects)
        spdlog::info("input {}: link back up ({} reconnects so far)", config_.input.interface, s.reconnects);
      drops += s.kernel_drops;
      seen_ = s;
    }
    if (drops > seen_drops_ && now - last_drop_log_s_ >= 1.0) {
      spdlog::warn(
          "input: {} frames dropped since the last report ({} in all): the processing thread fell behind "
          "(ring {} frames) or the kernel queue overflowed",
          drops - seen_drops_, drops, ring_.capacity());
      seen_drops_ = drops;
      last_drop_log_s_ = now;
    }
  }

  void health(double now) {
    const pipeline::PipelineDiagnostics d = pipeline_.diagnostics();
    const double dt = now - last_health_s_;
    const double cpu = cpu_s();
    std::uint64_t stale = 0;
    for (std::size_t i = 0; i < dsp::channel_count; ++i) stale += d.channel[i].stale_outputs;
    std::uint64_t drops = ring_.dropped();
    Text link = text("replay");
    if (bus_ != nullptr) {
      const ReaderStats s = bus_->stats();
      drops += s.kernel_drops;
      link = text("{} {}, {} reconnects", config_.input.interface, s.link_up ? "up" : "DOWN", s.reconnects);
    }
    const Text published = publisher_ == nullptr
                               ? Text{}
                               : text(", published {} ROM + {} event frames", publisher_->stats().rom_frames,
                                      publisher_->stats().event_frames);
    spdlog::info(
        "health: {:.0f} frames/s, ring {:.1f} % full, drops {}, stale grid values {}, events {}, cpu {:.1f} %, "
        "{}{}",
        static_cast<double>(d.frames - last_frames_) / dt,
        100.0 * static_cast<double>(ring_.read_available()) / static_cast<double>(ring_.capacity()), drops,
        stale - last_stale_, events_seen_, 100.0 * (cpu - last_cpu_s_) / dt, link.view(), published.view());
    for (std::size_t k = 0; k < WarningLimiter::kinds; ++k) {
      if (const std::uint64_t s = limiter_.take_suppressed(k); s > 0)
        spdlog::warn("{} more '{}' warnings not shown (log.warnings_per_min)", s,
                     pipeline::to_string(static_cast<pipeline::WarningKind>(k)));
    }
    last_frames_ = d.frames;
    last_stale_ = stale;
    last_cpu_s_ = cpu;
    last_health_s_ = now;
  }

  void reload() {
    try {
      // Off the frame path only in the sense that a signal asked for it: a few ms of file reading.
      spdlog::info("SIGHUP: reloading {}", options_.config_path);
      const DaemonConfig fresh = load_daemon_config(options_.config_path);
      if (publisher_ != nullptr) publisher_->reconfigure(fresh.publish.gate);
      limiter_.configure(fresh.log.warnings_per_min);
      // The level only: the other threads log through the same logger, and replacing it under
      // them is a race (spdlog's default logger); a new JSON file takes a restart.
      spdlog::default_logger()->set_level(spdlog::level::from_str(fresh.log.level));
      if (fresh.log.json_file != config_.log.json_file || fresh.log.json_max_bytes != config_.log.json_max_bytes ||
          fresh.log.json_files != config_.log.json_files)
        spdlog::warn("reload: the log.json_* settings take effect at the next start");
      spdlog::warn("reloaded {}: log level {}, publish thresholds (the ROM, state and input are kept)",
                   options_.config_path, fresh.log.level);
    } catch (const std::invalid_argument& e) {
      spdlog::error("reload of {} refused: {}; running on with the previous settings", options_.config_path, e.what());
    } catch (const config::ConfigError& e) {
      for (const auto& p : e.problems()) spdlog::error("reload: {}", p);
      spdlog::error("reload of {} refused; running on with the previous settings", options_.config_path);
    }
  }

  int shutdown() {
    if (replay_ != nullptr) replay_->stop();
    if (bus_ != nullptr) bus_->stop();
    // Drain what the reader already queued: nothing it received is lost on a clean stop.
    std::array<can::CanFrame, 256> batch{};
    while (const std::size_t n = ring_.pop_bulk(batch)) {
      for (std::size_t i = 0; i < n; ++i) push(batch[i]);
    }
    pipeline_.finish();
    while (pipeline_.fits_pending()) {
      pipeline_.poll();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    fitter_.request_stop();
    fitter_.join();
    drain();
    if (publisher_ != nullptr) publisher_->tick(pipeline_.rom(), data_ns_);  // the final word
    int rc = 0;
    for (const auto& w : pipeline::run_warnings(pipeline_)) spdlog::warn("run: {}", w.text);
    if (output_ != nullptr && !output_->stop()) rc = 1;
    if (state_ != nullptr) {
      if (state_->save_now()) {
        spdlog::info("state: {} written", state_->path());
      } else {
        rc = 1;
      }
    }
    const nlohmann::ordered_json analysis = keep_events() ? analysis_json() : nlohmann::ordered_json();
    if (!options_.json_path.empty() && !write_text(options_.json_path, analysis.dump(2) + "\n")) rc = 1;
    if (recorder_ != nullptr && !write_report(analysis)) rc = 1;
    health(wall_s());
    log_rom(pipeline_.rom());
    spdlog::info("stopped after {} frames, {} events; the processing thread parked on an empty ring {} times",
                 pipeline_.diagnostics().frames, events_seen_, doorbell_.parks());
    return rc;
  }

  [[nodiscard]] bool keep_events() const noexcept {
    return !options_.json_path.empty() || !options_.report_path.empty();
  }

  // The report's consumers on this (the processing) thread: the same as analyze --report's, with
  // its default FRF segment. The recorder's rows and VDV windows fill fixed buffers; its events
  // allocate, which only --report pays.
  void start_report() {
    recorder_ = std::make_unique<report::RunRecorder>(pipeline_);
    std::string_view error;
    if (!report::configure_frf(frf_, pipeline_.config().detector.sample_rate_hz, report::default_frf_segment, &error))
      throw std::invalid_argument(fmt::format("--report: the FRF: {}", error));
    observers_ = {&frf_, recorder_.get()};
    report::attach(pipeline_, observers_);
  }

  nlohmann::ordered_json analysis_json() const {
    nlohmann::ordered_json out;
    out["events"] = nlohmann::ordered_json::array();
    for (const auto& e : events_) out["events"].push_back(pipeline::event_json(e, pipeline_.first_frame_ns()));
    out["rom"] = pipeline::rom_json(pipeline_.rom());
    out["diagnostics"] = pipeline::diagnostics_json(pipeline_.diagnostics());
    out["diagnostics"]["ring_drops"] = ring_.dropped();
    out["diagnostics"]["warnings"] = warnings_json();
    return out;
  }

  // analyze --json's warnings list (the run report shows it): the configuration's fallbacks and
  // the run's findings; the per-frame time warnings, which analyze lists one by one, the daemon
  // logs as they come (rate-limited), so here they are one entry per kind with their count.
  nlohmann::ordered_json warnings_json() const {
    const std::string input = input_name();
    nlohmann::ordered_json j = nlohmann::ordered_json::array();
    const auto add = [&](pipeline::WarningKind kind, const std::string& message) {
      j.push_back({{"kind", pipeline::to_string(kind)}, {"file", input}, {"line", nullptr}, {"message", message}});
    };
    for (const auto& w : pipeline::fallback_warnings(pipeline_)) add(w.kind, w.text);
    for (const auto k : {pipeline::WarningKind::time_glitch, pipeline::WarningKind::time_jump}) {
      if (const std::uint64_t n = notices_[static_cast<std::size_t>(k)]; n > 0)
        add(k, fmt::format("{} frames (each in the daemon's log, up to log.warnings_per_min)", n));
    }
    for (const auto& w : pipeline::run_warnings(pipeline_)) add(w.kind, w.text);
    return j;
  }

  [[nodiscard]] std::string input_name() const {
    return replay_ != nullptr ? fmt::format("{}", fmt::join(options_.replay, ", "))
                              : fmt::format("{} (SocketCAN)", config_.input.interface);
  }

  static bool write_text(const std::string& path, const std::string& text) {
    std::ofstream f(path);
    f << text;
    f.close();
    if (!f) spdlog::error("{}: cannot write", path);
    return static_cast<bool>(f);
  }

  // The source block names what the daemon read: the replayed logs, or the bus.
  bool write_report(const nlohmann::ordered_json& analysis) {
    report::RunSource source;
    source.config_path = options_.config_path;
    source.dbc_path = config_.analyzer.dbc_path;
    source.log_path = input_name();
    if (replay_ != nullptr) {
      const ReplayStats s = replay_->stats();
      source.lines = s.lines;
      source.malformed_lines = s.malformed_lines;
    }
    source.wall_s = wall_s() - started_s_;
    std::string page;
    try {
      page = report::render_run_report(report::run_report_data(*recorder_, frf_, analysis, source));
    } catch (const std::exception& e) {
      spdlog::error("{}: cannot write the report: {}", options_.report_path, e.what());
      return false;
    }
    if (!write_text(options_.report_path, page)) return false;
    spdlog::info("report: {} written ({} events, {} without plots)", options_.report_path, analysis["events"].size(),
                 recorder_->dropped());
    return true;
  }

  const DaemonConfig& config_;
  const RunOptions& options_;
  can::Codec codec_;
  pipeline::Pipeline pipeline_;
  FrameRing ring_;
  rt::Doorbell doorbell_;  // rung by the reader after each push: wakes this thread from an empty ring
  std::unique_ptr<FrameOutput> output_;
  std::unique_ptr<RomPublisher> publisher_;  // after output_: it pushes into it
  std::int64_t period_ns_ = 0;
  std::int64_t last_publish_ns_ = 0;
  std::unique_ptr<ReplayReader> replay_;
  std::unique_ptr<SocketCanReader> bus_;
  std::unique_ptr<StateKeeper> state_;
  double started_s_ = 0.0;
  std::unique_ptr<report::RunRecorder> recorder_;  // --report only
  report::FrfCollector frf_;
  report::RunObservers observers_;
  std::array<std::uint64_t, WarningLimiter::kinds> notices_{};  // frame notices by warning kind
  std::jthread fitter_;                                         // last of the threads: stopped first, it uses pipeline_
  WarningLimiter limiter_;
  std::vector<pipeline::EventResult> events_;
  std::uint64_t events_seen_ = 0;
  std::int64_t data_ns_ = 0;
  double last_health_s_ = 0.0;
  double last_cpu_s_ = 0.0;
  double last_save_s_ = 0.0;
  double last_watch_s_ = 0.0;
  double last_drop_log_s_ = -1e9;
  std::uint64_t seen_drops_ = 0;
  ReaderStats seen_{};
  std::uint64_t last_frames_ = 0;
  std::uint64_t last_stale_ = 0;
};

}  // namespace

void request_stop() noexcept { stop_flag.store(true, std::memory_order_relaxed); }
void request_reload() noexcept { reload_flag.store(true, std::memory_order_relaxed); }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (const int s : {SIGTERM, SIGINT, SIGHUP}) sigaction(s, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

// The flags are not cleared here: a SIGTERM that arrives while the configuration loads (the
// handlers are installed first, main.cpp) stops the run as soon as it starts, drained and saved.
int run_daemon(const DaemonConfig& config, const RunOptions& options) {
  Processor p(config, options);
  return p.run();
}

}  // namespace dl::daemon

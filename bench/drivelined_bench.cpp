// drivelined_bench.cpp — the daemon's real-time figures (issue 9, "Real time"), as a benchmark.
//
// Design note. Google Benchmark times a loop; what the issue asks is a latency distribution of
// a paced stream between two threads, so this is a plain executable printing a table. It runs
// what daemon/daemon_run.cpp runs, piece by piece from drivelined_core: the config from
// config/drivelined.yaml, a FrameRing of input.ring_frames, the Pipeline with deferred fits on a
// fit thread (the daemon's loop: run_deferred_fit, else sleep 1 ms), RomPublisher into a
// FrameOutput (its own thread, a candump log in /tmp) and the daemon's async log (setup_log).
//
// Latency. A producer thread replays the recording (decoded into memory first, looped with a
// 1 s gap of data time, as ReplayReader does) into the ring at --rate frames/s of wall time,
// keeping the data time in the frame (the pipeline needs it) and the push time in a side array
// indexed by the ring's push ordinal: the consumer's k-th popped frame is the k-th pushed one,
// drops or not. The consumer is the daemon's loop (pop_bulk 256, push, poll, pop events, publish
// tick each publish.period_s of data time, health every log.health_period_s, park on the
// reader's doorbell when the ring was empty) and stamps steady_clock after each frame's push:
// latency = done - push, split into the wait in the ring (pop - push) and the service (done -
// pop). All side arrays are allocated and touched before the run, so the figures carry no page
// faults of the bench. The first row is the platform's own floor, run the same way with the
// pipeline left out: the wake-up latency every row carries (on a shared VM the guest's vCPU is
// not always run), sampled in a run of its own.
//
// At 8000 frames/s the 1671 frames/s recording plays at 4.8x its pace: every frame is a bound
// one and the grid rows and events come 4.8x as often as on the road, an upper bound on the
// work a real saturated bus (mostly frames the DBC does not bind) would cost.
//
// Run (release preset; stderr carries the daemon's log lines):
//   build/release/bin/drivelined_bench 2>/tmp/drivelined_bench.log
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "can/candump.hpp"
#include "can/codec.hpp"
#include "daemon/daemon_config.hpp"
#include "daemon/daemon_log.hpp"
#include "daemon/daemon_run.hpp"
#include "daemon/frame_output.hpp"
#include "daemon/frame_ring.hpp"
#include "daemon/rom_publisher.hpp"
#include "pipeline/pipeline.hpp"
#include "rt/doorbell.hpp"

namespace {

using dl::can::CanFrame;
using steady = std::chrono::steady_clock;

std::int64_t now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(steady::now().time_since_epoch()).count();
}
long thread_minor_faults() noexcept {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_minflt;
}
double thread_cpu_s() noexcept {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
struct ProcessUsage {
  double cpu_s = 0.0;
  long minor_faults = 0;
  long major_faults = 0;
};
ProcessUsage process_usage() noexcept {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return {static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
              1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec),
          u.ru_minflt, u.ru_majflt};
}

// The recording in memory, played back to back with a 1 s gap of data time between loops.
struct Recording {
  std::vector<CanFrame> frames;
  std::int64_t loop_ns = 0;
  [[nodiscard]] CanFrame at(std::uint64_t k) const noexcept {
    CanFrame f = frames[k % frames.size()];
    f.timestamp_ns += static_cast<std::int64_t>(k / frames.size()) * loop_ns;
    return f;
  }
};

Recording load_recording(const std::string& path) {
  dl::can::CandumpReader reader(path);
  Recording r;
  CanFrame f;
  while (reader.next(f)) r.frames.push_back(f);
  if (reader.error_count() != 0) {
    const std::string first = reader.diagnostics().empty() ? "" : ": " + reader.diagnostics()[0].to_string();
    throw std::runtime_error(fmt::format("{}: {} malformed lines{}", path, reader.error_count(), first));
  }
  if (r.frames.empty()) throw std::runtime_error(path + ": no frames");
  r.loop_ns = r.frames.back().timestamp_ns - r.frames.front().timestamp_ns + 1'000'000'000;
  return r;
}

enum class Wake : std::uint8_t {
  doorbell,  // the daemon: an empty ring parks on the reader's doorbell (rt/doorbell.hpp)
  sleep,     // the loop before: an empty ring sleeps idle_us
};

struct RunSettings {
  std::size_t deferred_fits = 8;
  Wake wake = Wake::doorbell;
  std::uint64_t frames = 480'000;
  double rate_hz = 8000.0;  // 0: as fast as the ring takes them (throughput)
  int idle_us = 250;        // Wake::sleep
  bool fifo = false;        // every thread SCHED_FIFO 10, as a CPUSchedulingPolicy=fifo drop-in would
  // The platform's floor: the same producer and wake-up, a consumer that only pops and stamps (no
  // pipeline, no publishing). What it measures is the machine's scheduling latency.
  bool bare = false;
};

// SCHED_FIFO for the calling thread; false (and said once) when the system refuses it.
bool go_fifo() noexcept {
  sched_param p{};
  p.sched_priority = 10;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
  if (rc != 0) std::fprintf(stderr, "drivelined_bench: SCHED_FIFO refused: %s\n", std::strerror(rc));
  return rc == 0;
}

// What each frame went through, for the slow-frame histogram.
enum FrameFlag : std::uint8_t {
  first_in_batch = 1U << 0,  // the consumer had just woken (or finished the previous batch)
  ended_event = 1U << 1,     // an event came out of the pipeline during this frame's push
  publish_tick = 1U << 2,    // the ROM was looked at and frames queued
  health_batch = 1U << 3,    // the health line ran just before this batch
};

// Side arrays indexed by push ordinal; touched before the run.
struct FrameTimes {
  std::vector<std::int64_t> push_ns, pop_ns, done_ns;
  std::vector<std::uint8_t> flags;
  explicit FrameTimes(std::uint64_t n) : push_ns(n, 0), pop_ns(n, 0), done_ns(n, 0), flags(n, 0) {}
};

// The reader thread: paced (rate_hz > 0, sleeping until each frame is due, drops counted as a
// bus would) or as fast as the ring has room (nothing dropped).
void produce(const Recording& rec, const RunSettings& s, dl::daemon::FrameRing& ring, FrameTimes& times,
             dl::rt::Doorbell& doorbell, double& cpu_s) {
  const double t0 = thread_cpu_s();
  const std::int64_t start_ns = now_ns();
  std::uint64_t pushed = 0;
  for (std::uint64_t k = 0; k < s.frames; ++k) {
    if (s.rate_hz > 0.0) {
      const auto due = start_ns + static_cast<std::int64_t>(static_cast<double>(k) * 1e9 / s.rate_hz);
      if (now_ns() < due) std::this_thread::sleep_until(steady::time_point(std::chrono::nanoseconds(due)));
    } else {
      while (ring.write_available() == 0) std::this_thread::yield();
    }
    if (pushed < times.push_ns.size()) times.push_ns[pushed] = now_ns();
    if (ring.try_push(rec.at(k))) ++pushed;
    if (s.wake == Wake::doorbell) doorbell.ring();
  }
  cpu_s = thread_cpu_s() - t0;
}

struct LoopStats {
  std::uint64_t frames = 0;
  std::uint64_t events = 0;
  std::uint64_t sleeps = 0;
  std::int64_t sleep_total_ns = 0;
  std::int64_t sleep_max_ns = 0;
  double cpu_s = 0.0;
  long minor_faults = 0;  // of the processing thread alone
};

// The daemon's processing thread (daemon_run.cpp, Processor::run/push/drain/health), with the
// bench's stamps. State and SIGHUP are left out (a writer thread 30 s apart; a flag test).
class DaemonLoop {
 public:
  DaemonLoop(const dl::daemon::DaemonConfig& c, const RunSettings& s, dl::daemon::FrameRing& ring, FrameTimes& times,
             const std::string& out_log)
      : config_(c),
        settings_(s),
        codec_(c.analyzer.dbc),
        pipeline_(codec_, with_fits(c, s)),
        ring_(ring),
        times_(times),
        output_(out_log, ""),
        publisher_(c.publish, output_) {
    period_ns_ = static_cast<std::int64_t>(c.publish.period_s * 1e9);
  }

  void run(const std::atomic<bool>& producer_done, dl::rt::Doorbell& doorbell) {
    const double t0 = thread_cpu_s();
    const long f0 = thread_minor_faults();
    double last_health_s = 1e-9 * static_cast<double>(now_ns());
    std::array<CanFrame, 256> batch{};
    while (true) {
      const std::size_t n = ring_.pop_bulk(batch);
      const std::int64_t pop = now_ns();
      for (std::size_t i = 0; i < n; ++i) push(batch[i], pop, i == 0);
      const double now_s = 1e-9 * static_cast<double>(now_ns());
      if (now_s - last_health_s >= config_.log.health_period_s) {
        health(now_s - last_health_s);
        last_health_s = now_s;
      }
      if (n == 0) {
        if (producer_done.load(std::memory_order_acquire) && ring_.read_available() == 0) break;
        idle(doorbell, producer_done);
      }
    }
    stats_.cpu_s = thread_cpu_s() - t0;
    stats_.minor_faults = thread_minor_faults() - f0;
  }

  // After the run: the events still being fitted, as the daemon's shutdown does.
  void finish() noexcept {
    pipeline_.finish();
    while (pipeline_.fits_pending()) {
      drain();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    drain();
    output_.stop();
  }

  dl::pipeline::Pipeline& pipeline() noexcept { return pipeline_; }
  [[nodiscard]] const LoopStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const dl::daemon::PublisherStats& publisher() const noexcept { return publisher_.stats(); }

 private:
  static dl::pipeline::PipelineConfig with_fits(const dl::daemon::DaemonConfig& c, const RunSettings& s) {
    dl::pipeline::PipelineConfig p = c.analyzer.pipeline;
    p.deferred_fits = s.deferred_fits;
    return p;
  }

  void push(const CanFrame& f, std::int64_t pop_ns, bool first) noexcept {
    std::uint8_t flags = first ? first_in_batch : 0;
    if (first && health_ran_) flags |= health_batch;
    health_ran_ = false;
    if (settings_.bare) {
      stamp(pop_ns, flags);
      return;
    }
    pipeline_.push(f);
    data_ns_ = f.timestamp_ns;
    if (drain()) flags |= ended_event;
    if (data_ns_ - last_publish_ns_ >= period_ns_) {
      publisher_.tick(pipeline_.rom(), data_ns_);
      last_publish_ns_ = data_ns_;
      flags |= publish_tick;
    }
    stamp(pop_ns, flags);
  }

  void stamp(std::int64_t pop_ns, std::uint8_t flags) noexcept {
    const std::uint64_t k = stats_.frames++;
    if (k < times_.done_ns.size()) {
      times_.done_ns[k] = now_ns();
      times_.pop_ns[k] = pop_ns;
      times_.flags[k] = flags;
    }
  }

  // Returns whether an event came out. One log line per event, as the daemon writes.
  bool drain() noexcept {
    pipeline_.poll();
    bool any = false;
    dl::pipeline::EventResult r;
    while (pipeline_.pop_event(r)) {
      any = true;
      ++stats_.events;
      spdlog::info("event #{} {} gear {}: shuffle {:.3f} Hz zeta {:.3f}, lash {:.2f} deg, vdv {:.3f}", r.event.id,
                   dl::detect::to_string(r.event.type), r.event.gear, r.shuffle.freq_hz, r.shuffle.zeta,
                   r.lash.lash_deg, r.vdv);
      publisher_.event(r, data_ns_);
    }
    dl::pipeline::VdvWindowResult w;
    while (pipeline_.pop_window(w)) {
    }
    dl::pipeline::FrameNotice notice;
    while (pipeline_.pop_notice(notice)) {
    }
    return any;
  }

  void health(double dt_s) {
    const dl::pipeline::PipelineDiagnostics d = pipeline_.diagnostics();
    spdlog::info("health: {:.0f} frames/s, ring {} queued, drops {}, events {}",
                 static_cast<double>(d.frames - last_frames_) / dt_s, ring_.read_available(), ring_.dropped(),
                 stats_.events);
    last_frames_ = d.frames;
    health_ran_ = true;
  }

  void idle(dl::rt::Doorbell& doorbell, const std::atomic<bool>& producer_done) noexcept {
    const std::int64_t t = now_ns();
    if (settings_.wake == Wake::sleep) {
      std::this_thread::sleep_for(std::chrono::microseconds(settings_.idle_us));
    } else {
      doorbell.wait_for(dl::daemon::idle_timeout_ns,
                        [&] { return ring_.read_available() == 0 && !producer_done.load(std::memory_order_acquire); });
    }
    const std::int64_t slept = now_ns() - t;
    ++stats_.sleeps;
    stats_.sleep_total_ns += slept;
    stats_.sleep_max_ns = std::max(stats_.sleep_max_ns, slept);
  }

  const dl::daemon::DaemonConfig& config_;
  const RunSettings& settings_;
  dl::can::Codec codec_;
  dl::pipeline::Pipeline pipeline_;
  dl::daemon::FrameRing& ring_;
  FrameTimes& times_;
  dl::daemon::FrameOutput output_;
  dl::daemon::RomPublisher publisher_;
  std::int64_t period_ns_ = 0;
  std::int64_t last_publish_ns_ = 0;
  std::int64_t data_ns_ = 0;
  std::uint64_t last_frames_ = 0;
  bool health_ran_ = false;
  LoopStats stats_{};
};

struct RunResult {
  LoopStats loop;
  double wall_s = 0.0;
  double producer_cpu_s = 0.0;
  double fit_cpu_s = 0.0;
  ProcessUsage process;  // over the run
  std::uint64_t drops = 0;
  std::uint64_t fit_waits = 0;
  std::uint64_t fits_deferred = 0;
  std::uint64_t rom_frames = 0;
};

// One run: producer, consumer (this thread) and, with deferred fits, the daemon's fit thread.
RunResult run_once(const dl::daemon::DaemonConfig& c, const Recording& rec, const RunSettings& s, FrameTimes& times) {
  dl::daemon::FrameRing ring(c.input.ring_frames);
  const std::string out_log = (std::filesystem::temp_directory_path() / "drivelined_bench_out.log").string();
  DaemonLoop loop(c, s, ring, times, out_log);
  RunResult r;
  std::atomic<bool> fits_stop{false};
  std::thread fitter;
  if (s.deferred_fits > 0) {
    fitter = std::thread([&] {
      if (s.fifo) go_fifo();
      const double t0 = thread_cpu_s();
      while (!fits_stop.load(std::memory_order_relaxed)) {
        if (!loop.pipeline().run_deferred_fit()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      r.fit_cpu_s = thread_cpu_s() - t0;
    });
  }
  dl::rt::Doorbell doorbell;
  std::atomic<bool> producer_done{false};
  const ProcessUsage u0 = process_usage();
  const std::int64_t t0 = now_ns();
  std::thread producer([&] {
    if (s.fifo) go_fifo();
    produce(rec, s, ring, times, doorbell, r.producer_cpu_s);
    producer_done.store(true, std::memory_order_release);
    doorbell.ring();
  });
  if (s.fifo) go_fifo();
  loop.run(producer_done, doorbell);
  r.wall_s = 1e-9 * static_cast<double>(now_ns() - t0);
  producer.join();
  if (s.fifo) {
    const sched_param normal{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  }
  loop.finish();
  fits_stop.store(true);
  if (fitter.joinable()) fitter.join();
  const ProcessUsage u1 = process_usage();
  r.process = {u1.cpu_s - u0.cpu_s, u1.minor_faults - u0.minor_faults, u1.major_faults - u0.major_faults};
  r.loop = loop.stats();
  r.drops = ring.dropped();
  const dl::pipeline::PipelineDiagnostics d = loop.pipeline().diagnostics();
  r.fit_waits = d.fit_waits;
  r.fits_deferred = d.fits_deferred;
  r.rom_frames = loop.publisher().rom_frames + loop.publisher().event_frames;
  return r;
}

struct Percentiles {
  double p50_us = 0.0, p99_us = 0.0, p999_us = 0.0, max_us = 0.0;
  std::uint64_t over_1ms = 0, over_2ms = 0;
};

Percentiles percentiles(std::vector<std::int64_t> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    return 1e-3 * static_cast<double>(v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]);
  };
  p.p50_us = at(0.5);
  p.p99_us = at(0.99);
  p.p999_us = at(0.999);
  p.max_us = 1e-3 * static_cast<double>(v.back());
  p.over_1ms = static_cast<std::uint64_t>(v.end() - std::upper_bound(v.begin(), v.end(), 1'000'000));
  p.over_2ms = static_cast<std::uint64_t>(v.end() - std::upper_bound(v.begin(), v.end(), 2'000'000));
  return p;
}

std::string row(const char* what, const Percentiles& p) {
  return fmt::format("| {} | {:.1f} | {:.1f} | {:.1f} | {:.1f} | {} | {} |", what, p.p50_us, p.p99_us, p.p999_us,
                     p.max_us, p.over_1ms, p.over_2ms);
}

std::string flag_names(std::uint8_t f) {
  std::string s;
  if ((f & first_in_batch) != 0) s += "first-in-batch ";
  if ((f & ended_event) != 0) s += "ended-event ";
  if ((f & publish_tick) != 0) s += "publish-tick ";
  if ((f & health_batch) != 0) s += "after-health ";
  return s.empty() ? "-" : s;
}

// Frames whose `part` (ns) exceeds `limit_ns`, by what they went through, and the slowest few.
template <class Part>
void slow_frames(const char* what, const FrameTimes& t, std::uint64_t n, std::int64_t limit_ns, Part&& part) {
  std::array<std::uint64_t, 16> by_flags{};
  std::vector<std::uint64_t> order(n);
  std::uint64_t slow = 0;
  for (std::uint64_t k = 0; k < n; ++k) {
    order[k] = k;
    if (part(k) <= limit_ns) continue;
    ++slow;
    ++by_flags[t.flags[k] & 0x0FU];
  }
  fmt::print("{} over {:.0f} us: {}; by what they went through:\n", what, 1e-3 * static_cast<double>(limit_ns), slow);
  for (std::size_t f = 0; f < by_flags.size(); ++f) {
    if (by_flags[f] != 0) fmt::print("  {:8} {}\n", by_flags[f], flag_names(static_cast<std::uint8_t>(f)));
  }
  const std::size_t top = std::min<std::size_t>(5, order.size());
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(top), order.end(),
                    [&](std::uint64_t a, std::uint64_t b) { return part(a) > part(b); });
  fmt::print("  slowest: frame, at s, latency us = wait in ring + service, flags\n");
  for (std::size_t i = 0; i < top; ++i) {
    const std::uint64_t k = order[i];
    fmt::print(
        "  {:8} {:7.3f} {:8.1f} = {:8.1f} + {:7.1f}  {}\n", k, 1e-9 * static_cast<double>(t.push_ns[k] - t.push_ns[0]),
        1e-3 * static_cast<double>(t.done_ns[k] - t.push_ns[k]), 1e-3 * static_cast<double>(t.pop_ns[k] - t.push_ns[k]),
        1e-3 * static_cast<double>(t.done_ns[k] - t.pop_ns[k]), flag_names(t.flags[k]));
  }
}

void report_latency(const char* name, const RunSettings& s, const RunResult& r, const FrameTimes& t) {
  const std::uint64_t n = std::min<std::uint64_t>(r.loop.frames, t.done_ns.size());
  std::vector<std::int64_t> total(n), wait(n), service(n);
  for (std::uint64_t k = 0; k < n; ++k) {
    total[k] = t.done_ns[k] - t.push_ns[k];
    wait[k] = t.pop_ns[k] - t.push_ns[k];
    service[k] = t.done_ns[k] - t.pop_ns[k];
  }
  const std::string idle = s.wake == Wake::sleep ? fmt::format("sleep {} us", s.idle_us) : "doorbell wake";
  fmt::print("\n### {}: deferred_fits {}, {} when idle, {}, {} frames at {:.0f} frames/s, {:.1f} s\n", name,
             s.deferred_fits, idle, s.fifo ? "SCHED_FIFO" : "SCHED_OTHER", n, s.rate_hz, r.wall_s);
  fmt::print("| latency (us) | p50 | p99 | p99.9 | max | > 1 ms | > 2 ms |\n|---|---|---|---|---|---|---|\n");
  fmt::print("{}\n{}\n{}\n", row("frame to processed", percentiles(total)),
             row("  wait in the ring", percentiles(wait)),
             row("  service (push, drain, publish)", percentiles(service)));
  fmt::print("cpu, % of one core: consumer {:.2f}, fit thread {:.2f}, producer {:.2f}, process {:.2f}\n",
             100.0 * r.loop.cpu_s / r.wall_s, 100.0 * r.fit_cpu_s / r.wall_s, 100.0 * r.producer_cpu_s / r.wall_s,
             100.0 * r.process.cpu_s / r.wall_s);
  fmt::print(
      "events {}, fits deferred {}, frame path waited for a fit slot {}, ring drops {}, ROM frames {}, "
      "idle waits {} (mean {:.0f} us, max {:.0f} us), page faults minor {} (processing thread {}) major {}\n",
      r.loop.events, r.fits_deferred, r.fit_waits, r.drops, r.rom_frames, r.loop.sleeps,
      r.loop.sleeps > 0 ? 1e-3 * static_cast<double>(r.loop.sleep_total_ns) / static_cast<double>(r.loop.sleeps) : 0.0,
      1e-3 * static_cast<double>(r.loop.sleep_max_ns), r.process.minor_faults, r.loop.minor_faults,
      r.process.major_faults);
  slow_frames("frames (frame to processed)", t, n, 1'000'000, [&](std::uint64_t k) { return total[k]; });
  slow_frames("frames (service alone)", t, n, 200'000, [&](std::uint64_t k) { return service[k]; });
}

void report_throughput(const RunResult& r) {
  fmt::print("\n### throughput: ring + daemon loop, deferred fits, producer as fast as the ring takes\n");
  fmt::print("{} frames in {:.3f} s: {:.2f} M frames/s; consumer cpu {:.3f} s; events {}; fit waits {}; drops {}\n",
             r.loop.frames, r.wall_s, 1e-6 * static_cast<double>(r.loop.frames) / r.wall_s, r.loop.cpu_s, r.loop.events,
             r.fit_waits, r.drops);
}

// The timed part of a reference: a body restarts it after its setup (codec, pipeline).
struct Stopwatch {
  std::int64_t t0_ns = now_ns();
  double c0_s = thread_cpu_s();
  void restart() noexcept {
    t0_ns = now_ns();
    c0_s = thread_cpu_s();
  }
};

// A reference: one pass of `body` over n looped frames on this thread, M frames/s of wall time.
template <class F>
void reference(const char* what, const Recording& rec, std::uint64_t n, F&& body) {
  std::vector<CanFrame> frames(n);
  for (std::uint64_t k = 0; k < n; ++k) frames[k] = rec.at(k);
  Stopwatch w;
  const std::uint64_t check = body(frames, w);
  const double wall_s = 1e-9 * static_cast<double>(now_ns() - w.t0_ns);
  fmt::print("| {} | {:.2f} | {:.3f} | {:.3f} | {} |\n", what, 1e-6 * static_cast<double>(n) / wall_s, wall_s,
             thread_cpu_s() - w.c0_s, check);
}

std::uint64_t byte_sum(const std::vector<CanFrame>& frames, Stopwatch& /*already running*/) {
  std::uint64_t sum = 0;
  for (const CanFrame& f : frames) {
    for (const std::uint8_t b : f.payload()) sum += b;
  }
  return sum;
}

std::uint64_t decode_only(const dl::daemon::DaemonConfig& c, const std::vector<CanFrame>& frames, Stopwatch& w) {
  const dl::can::Codec codec(c.analyzer.dbc);
  std::vector<dl::can::SignalRef> refs;
  for (const auto& b : c.analyzer.pipeline.channels) {
    if (b) refs.push_back({b->message, b->signal});
  }
  const dl::can::SignalSelection sel(codec, refs);
  std::vector<dl::can::SlotValue> out(sel.max_bound_per_message());
  std::uint64_t values = 0;
  w.restart();
  for (const CanFrame& f : frames) {
    const std::int32_t m = codec.find_index(f.id, f.is_extended());
    if (m >= 0) values += sel.decode(m, f, out);
  }
  return values;
}

// Pipeline::push and the event drain only, one thread; deferred: a fit thread as the daemon's.
std::uint64_t push_alone(const dl::daemon::DaemonConfig& c, std::size_t deferred, const std::vector<CanFrame>& frames,
                         Stopwatch& w) {
  const dl::can::Codec codec(c.analyzer.dbc);
  dl::pipeline::PipelineConfig pc = c.analyzer.pipeline;
  pc.deferred_fits = deferred;
  dl::pipeline::Pipeline p(codec, pc);
  std::atomic<bool> stop{false};
  std::thread fitter;
  if (deferred > 0) {
    fitter = std::thread([&] {
      while (!stop.load(std::memory_order_relaxed)) {
        if (!p.run_deferred_fit()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
  }
  std::uint64_t events = 0;
  dl::pipeline::EventResult e;
  w.restart();
  for (const CanFrame& f : frames) {
    p.push(f);
    while (p.pop_event(e)) ++events;
  }
  stop.store(true);
  if (fitter.joinable()) fitter.join();
  return events;
}

void references(const dl::daemon::DaemonConfig& c, const Recording& rec, std::uint64_t n) {
  fmt::print("\n### references, same frames, one thread, in memory\n");
  fmt::print("| loop | M frames/s | wall s | cpu s | check |\n|---|---|---|---|---|\n");
  reference("sum of payload bytes", rec, n, byte_sum);
  reference("decode only (id lookup + bound signals)", rec, n,
            [&](const std::vector<CanFrame>& f, Stopwatch& w) { return decode_only(c, f, w); });
  reference("Pipeline::push alone, deferred fits (8, fit thread)", rec, n,
            [&](const std::vector<CanFrame>& f, Stopwatch& w) { return push_alone(c, 8, f, w); });
  reference("Pipeline::push alone, inline fits", rec, n,
            [&](const std::vector<CanFrame>& f, Stopwatch& w) { return push_alone(c, 0, f, w); });
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown";
}

std::string loadavg() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

struct Options {
  std::string config = std::string(DRIVELINE_SOURCE_DIR) + "/config/drivelined.yaml";
  std::string recording = std::string(DRIVELINE_SOURCE_DIR) + "/data/recordings/mixed_drive.log.xz";
  double seconds = 60.0;
  double rate_hz = 8000.0;
  std::uint64_t throughput_frames = 3'000'000;
  bool no_latency = false, no_throughput = false, no_references = false, no_what_if = false;
  int daemon_runs = 0;  // > 0: only the daemon's own latency row, this many times
};

void latency_run(const char* name, const dl::daemon::DaemonConfig& c, const Recording& rec, const Options& o,
                 RunSettings s) {
  s.frames = static_cast<std::uint64_t>(o.seconds * o.rate_hz);
  s.rate_hz = o.rate_hz;
  FrameTimes times(s.frames);
  fmt::print("\nload average before: {}\n", loadavg());
  const RunResult r = run_once(c, rec, s, times);
  report_latency(name, s, r, times);
  std::fflush(stdout);
}

int run(const Options& o) {
  const dl::daemon::DaemonConfig c = dl::daemon::load_daemon_config(o.config);
  dl::daemon::LogSettings log = c.log;
  dl::daemon::setup_log(log, "");
  const Recording rec = load_recording(o.recording);
  fmt::print("## drivelined_bench\ncpu: {} ({} threads)\nrecording: {} ({} frames, {:.1f} s)\n", cpu_model(),
             std::thread::hardware_concurrency(), o.recording, rec.frames.size(),
             1e-9 * static_cast<double>(rec.loop_ns));
  if (o.daemon_runs > 0) {
    for (int k = 0; k < o.daemon_runs; ++k) latency_run("latency, the daemon as it is", c, rec, o, {});
    dl::daemon::flush_log();
    return 0;
  }
  if (!o.no_references) references(c, rec, o.throughput_frames);
  if (!o.no_latency) {
    latency_run("reference, the platform: the same wake-up, no pipeline", c, rec, o, {.bare = true});
    latency_run("latency, the daemon as it is", c, rec, o, {});
    latency_run("latency, fits inline", c, rec, o, {.deferred_fits = 0});
    if (!o.no_what_if) {
      latency_run("what-if: SCHED_FIFO (a systemd drop-in)", c, rec, o, {.fifo = true});
      latency_run("reference, the platform under SCHED_FIFO", c, rec, o, {.fifo = true, .bare = true});
      latency_run("what-if: idle sleep 250 us (the daemon before)", c, rec, o, {.wake = Wake::sleep});
    }
  }
  if (!o.no_throughput) {
    const RunSettings s{.frames = o.throughput_frames, .rate_hz = 0.0};
    FrameTimes times(s.frames);
    report_throughput(run_once(c, rec, s, times));
  }
  dl::daemon::flush_log();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"drivelined's real-time figures: latency at a paced rate, throughput, references"};
  Options o;
  app.add_option("--config", o.config, "drivelined.yaml")->check(CLI::ExistingFile);
  app.add_option("--recording", o.recording, "candump log (.xz) replayed, looped")->check(CLI::ExistingFile);
  app.add_option("--seconds", o.seconds, "wall time of each latency run")->check(CLI::Range(1.0, 3600.0));
  app.add_option("--rate", o.rate_hz, "frames/s of the paced replay")->check(CLI::Range(100.0, 1e6));
  app.add_option("--throughput-frames", o.throughput_frames, "frames of the throughput run and references")
      ->check(CLI::Range(1000, 100'000'000));
  app.add_flag("--no-latency", o.no_latency, "skip the latency runs");
  app.add_flag("--no-throughput", o.no_throughput, "skip the throughput run");
  app.add_flag("--no-references", o.no_references, "skip the references");
  app.add_flag("--no-what-if", o.no_what_if, "skip the what-if latency run");
  app.add_option("--daemon-runs", o.daemon_runs, "only the daemon's latency row, this many times in a row")
      ->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  try {
    return run(o);
  } catch (const dl::config::ConfigError& e) {
    for (const auto& p : e.problems()) std::fprintf(stderr, "drivelined_bench: %s\n", p.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "drivelined_bench: %s\n", e.what());
  }
  return 2;
}

// pipeline.hpp — the analysis pipeline shared by the daemon and `driveline analyze`:
// CAN frames in -> decoded channel values -> ChannelBank grid rows -> TIS-plane projection ->
// event detector -> per-event shuffle and lash estimates -> per-gear ROM store; VDV / TWVDV per
// 1.5 s window and per event (peak hold).
//
// Design note. The pipeline is a library object: no sockets, threads, clocks or printing. Its
// owner feeds frames (push) in time order and drains two fixed-capacity output rings (events,
// VDV windows); when the owner does not keep up, the oldest outputs are kept and the new ones
// dropped and counted (discard_new). Construction compiles the channel binding once (a
// can::SignalSelection over the DBC), sizes every buffer, and throws on a bad configuration;
// after that push() and finish() are noexcept and allocate nothing.
//
// Binding: a logical channel (dsp::Channel) is bound to one (message, signal) of the DBC, with a
// scale and offset into the channel's unit (for instance m/s^2 -> g for seat_accel_x_g). Each
// channel's nominal cycle is the message's GenMsgCycleTime when the DBC gives one. Channels that
// are not bound are absent: they never hold rows back, and the features needing them are off
// (their metrics invalid, their estimators counted as skipped).
//
// Health (habit 8): frames, error/remote frames, unknown ids, frames of unbound messages, signals
// a bound frame failed to carry (decode failures), per-channel resampler counters (gaps,
// duplicates, backwards, stale outputs), detector rejections, estimator statuses, ROM outlier
// rejections and output-ring drops are all counters in diagnostics().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "can/can_frame.hpp"
#include "can/codec.hpp"
#include "detect/event.hpp"
#include "detect/event_detector.hpp"
#include "dsp/channels.hpp"
#include "dsp/vdv.hpp"
#include "estimate/lag.hpp"
#include "estimate/lash.hpp"
#include "estimate/shuffle.hpp"
#include "estimate/stats.hpp"
#include "pipeline/channel_values.hpp"
#include "pipeline/frame_clock.hpp"
#include "rom/rom_store.hpp"
#include "rt/spsc_ring.hpp"

namespace dl::pipeline {

struct ChannelBinding {
  std::string message;  // BO_ name
  std::string signal;   // SG_ name
  double scale = 1.0;   // channel value = scale * physical + offset
  double offset = 0.0;
  // Enumerated channels (channel_values.hpp): decoded value -> the channel's code, instead of
  // scale/offset; a value not listed is unexpected (counted, dropped). Empty: the channel's own
  // codes are expected as they are.
  std::vector<ValueCode> values;
  // How long before its frame's timestamp the value was measured (s, >= 0): a speed counted over
  // a message cycle describes the middle of that cycle, half a cycle before the frame; a filtered
  // bridge lags by its group delay. The resampler places the value at frame time - latency_s, so
  // every estimator sees the channels aligned (a lag between relative speed and torque biases the
  // lash loop). In the analyzer file a number or `half_cycle` (from the DBC's GenMsgCycleTime).
  double latency_s = 0.0;
};

// `automatic` ("auto" in YAML): per event, of TIS, prop torque and (lock-up locked through the
// decay only: an open converter decouples it) engine speed, the fit whose model explains most of
// its signal (the largest r² among the accepted ones). Every state of a linear
// driveline rings at the same poles; what differs from sensor to sensor is the noise, and no
// one sensor is the quiet one on every vehicle (a TCM's TIS on a coarse wheel, a filtered bridge).
enum class ShuffleSignal : std::uint8_t { tis, tos, diff, prop_torque, engine, automatic };
[[nodiscard]] std::string_view to_string(ShuffleSignal s) noexcept;  // the YAML name
enum class LashDownstream : std::uint8_t { wheel, diff };

// The data-driven check of the declared latencies (estimate/lag.hpp): on each TI event whose lash
// fit located the traverse, the lag of the relative speed (TIS less the lash's downstream speed)
// behind the prop torque's derivative where the lash is closed, pooled per recording. It only
// reports (diagnostics.alignment, a warning); nothing it finds changes the analysis. Off by
// default: on the twin it follows a change of latency but reads -4.4 ms with the latencies right
// (estimate/lag.hpp says why), so its absolute figure would warn about aligned channels.
struct AlignmentConfig {
  bool estimate_lag = false;
  estimate::LagConfig lag{};
  std::size_t min_events = 5;    // usable tip-ins before an interval (and a warning) is given
  double warn_margin_s = 0.002;  // warn when the 95 % interval clears 0 by more than this
};

struct PipelineConfig {
  std::array<std::optional<ChannelBinding>, dsp::channel_count> channels{};
  dsp::ChannelBankConfig bank = dsp::default_channel_bank_config();  // `present` is set from `channels`
  detect::DetectorConfig detector{};
  estimate::ShuffleConfig shuffle{};
  ShuffleSignal shuffle_signal = ShuffleSignal::automatic;
  bool shuffle_onset_from_detector = true;  // false: the estimator searches the onset itself
  estimate::LashConfig lash{};
  bool lash_enabled = true;
  // A counted downstream speed whose count exceeds this at the TIS plane is warned about (the
  // per-event lash then carries count / sqrt 6 of uncertainty; see LashWindow).
  double lash_max_count_deg = 5.0;
  LashDownstream lash_downstream =
      LashDownstream::diff;  // the ring gear: past every rear lash, before the half-shaft wind-up
  AlignmentConfig alignment{};
  estimate::RobustStatsConfig stats{};
  dsp::TwvdvConfig twvdv{};
  double tire_radius_m = 0.0;  // TOSSd (Eq. 21) when there is no seat accelerometer; no default (the
                               // analyzer file's vehicle.tire_rolling_radius_m), 0 fails configure
  FrameClockConfig clock{};
  std::size_t event_queue = 256;
  std::size_t window_queue = 1024;
  // Where the shuffle and lash fits run (1-7 ms per event). 0: inside push()/finish(), on the
  // frame path (driveline analyze). N > 0: the event's window is copied into one of N slots and
  // fitted by run_deferred_fit() on another thread; push()/poll() apply the results in event
  // order, so the events and the ROM are the same as inline (the daemon: no frame waits on a fit).
  std::size_t deferred_fits = 0;
};

// One analysed event: the detector's metrics and the estimators' results.
struct EventResult {
  detect::Event event{};
  estimate::ShuffleEstimate shuffle{};
  bool shuffle_run = false;                           // false: skipped (signal absent or invalid in the window)
  ShuffleSignal shuffle_signal = ShuffleSignal::tis;  // the signal `shuffle` was estimated from
  double downstream_count_deg = 0.0;                  // Pipeline::downstream_count_deg at the event
  estimate::LashEstimate lash{};
  bool lash_run = false;        // TI events only, when the channels are there
  estimate::LagEstimate lag{};  // the speeds' lag behind dT/dt (AlignmentConfig)
  bool lag_run = false;         // the lash fit located the traverse and estimate_lag is on
  estimate::AddResult rom_shuffle = estimate::AddResult::nonfinite;  // what the ROM store did with the estimate
  estimate::AddResult rom_lash = estimate::AddResult::nonfinite;
  bool in_rom_shuffle = false;  // offered to the store at all
  bool in_rom_lash = false;
  // What was offered (valid when in_rom_shuffle / in_rom_lash): the daemon journals these for
  // its state file and gives them back through Pipeline::restore_rom after a restart.
  rom::RomEntry rom_shuffle_entry{};
  rom::RomEntry rom_lash_entry{};
  bool vdv_valid = false;
  double vdv = 0.0;    // peak of the windows overlapping the event, m/s^1.75
  double twvdv = 0.0;  // same for TWVDV (the configured form)
};

struct VdvWindowResult {
  std::int64_t t_start_ns = 0;
  std::int64_t t_end_ns = 0;
  dsp::TwvdvWindow window{};
  bool seat = true;  // false: the acceleration is TOSSd (Eq. 21)
};

// An enumerated channel's values outside its map (first few distinct ones kept for the warning).
struct UnexpectedValues {
  std::uint64_t count = 0;
  std::array<double, 4> sample{};
  std::uint8_t distinct = 0;
  std::uint64_t first_frame = 0;
};

// What the lag estimate found over the run so far (diagnostics.alignment), beside the latencies
// the binding declared for the channels it compared.
struct AlignmentDiagnostics {
  bool enabled = false;
  std::array<std::uint64_t, 16> status{};                  // by estimate::LagStatus
  std::uint64_t skipped = 0;                               // TI events with a lash run but no traverse located
  estimate::LagSummary residual{};                         // positive: the speeds late; interval from min_events on
  dsp::Channel downstream = dsp::Channel::diff_speed_rpm;  // the lash's downstream speed
  double tiss_latency_s = 0.0;                             // declared (0 when unbound)
  double downstream_latency_s = 0.0;                       // the wheels: their mean
  double torque_latency_s = 0.0;
};

struct PipelineDiagnostics {
  std::uint64_t frames = 0;
  std::uint64_t error_frames = 0;
  std::uint64_t remote_frames = 0;
  std::uint64_t unknown_ids = 0;
  std::uint64_t unbound_frames = 0;   // known message, no bound signal
  std::uint64_t decode_failures = 0;  // bound signals a bound frame did not carry (short, muxed out)
  std::uint64_t time_backwards = 0;   // frames older than the newest one, within the backward limit
  std::uint64_t time_glitches = 0;    // frames out of line with their neighbours (dropped)
  std::uint64_t time_jumps = 0;       // discontinuities: a new segment started there
  std::uint64_t rows = 0;
  std::array<dsp::ResamplerCounters, dsp::channel_count> channel{};
  std::array<bool, dsp::channel_count> present{};
  detect::DetectorCounters detector{};
  std::array<std::uint64_t, 16> shuffle_status{};  // by estimate::ShuffleStatus
  std::array<std::uint64_t, 16> lash_status{};     // by estimate::LashStatus
  double lash_count_deg = 0.0;                     // the largest downstream count (TIS plane, deg) a lash estimate had
  int lash_count_gear = 0;                         // ... and its gear
  std::uint64_t shuffle_skipped = 0;               // signal absent/invalid in the window
  std::uint64_t lash_skipped = 0;
  std::uint64_t rom_shuffle_accepted = 0;
  std::uint64_t rom_shuffle_rejected = 0;  // 2-sigma outliers
  std::uint64_t rom_shuffle_pending = 0;   // in the warm-up
  std::uint64_t rom_lash_accepted = 0;
  std::uint64_t rom_lash_rejected = 0;
  std::uint64_t rom_lash_pending = 0;
  std::uint64_t sb_not_in_rom = 0;  // stabs are reported but not averaged (their decay is mixed)
  std::uint64_t vdv_windows = 0;
  std::uint64_t vdv_invalid_windows = 0;
  std::uint64_t events_dropped = 0;  // output ring full
  std::uint64_t windows_dropped = 0;
  std::uint64_t fits_deferred = 0;    // events whose fits ran on the fit thread
  std::uint64_t fit_waits = 0;        // events that found every fit slot busy and waited for one
  std::uint64_t dlc_mismatches = 0;   // frames of bound messages whose length differs from the DBC's
  std::uint64_t notices_dropped = 0;  // frame notices the owner did not drain in time
  std::array<UnexpectedValues, dsp::channel_count> unexpected{};  // enumerated channels only
  AlignmentDiagnostics alignment{};
  // Rows with the TCM's lock-up state k (0 open, 1 slipping, 2 locked) and engine and TIS
  // speed valid, and of those the ones with no flare (|engine - TIS| < detector.lock_flare_rpm):
  // a state that disagrees with the speeds is a misread encoding.
  std::array<std::uint64_t, 3> tcc_rows{};
  std::array<std::uint64_t, 3> tcc_rows_no_flare{};
};

// Fixed-capacity FIFO for the outputs (capacity set once; discard-new when full).
template <class T>
class OutputRing {
 public:
  void reserve(std::size_t capacity) {
    items_.assign(capacity + 1, T{});
    head_ = tail_ = 0;
  }
  bool push(const T& v) noexcept {
    if (items_.empty()) return false;  // never reserved: the modulo below would divide by zero
    const std::size_t next = (tail_ + 1) % items_.size();
    if (next == head_) return false;
    items_[tail_] = v;
    tail_ = next;
    return true;
  }
  bool pop(T& out) noexcept {
    if (items_.empty() || head_ == tail_) return false;
    out = items_[head_];
    head_ = (head_ + 1) % items_.size();
    return true;
  }

 private:
  std::vector<T> items_;
  std::size_t head_ = 0;
  std::size_t tail_ = 0;
};

// Something one frame showed that the owner should tell the user, with that frame's file:line
// or bus time: a glitch or a jump of the stream's clock, or the first frame of a bound message
// whose length differs from the DBC's or whose bound signals could not be decoded (later ones
// of that message are only counted: see MessageHealth). `frame` is the ordinal (1-based, in push
// order) of the frame concerned; for a time event that is the frame held back, the one pushed
// before the current one (or the last).
enum class NoticeKind : std::uint8_t { time_glitch, time_jump, dlc_mismatch, decode_failure, unexpected_value };
struct FrameNotice {
  NoticeKind kind = NoticeKind::time_glitch;
  std::uint64_t frame = 0;
  std::int64_t t_ns = 0;                          // that frame's timestamp
  std::int64_t previous_ns = 0;                   // time events: the newest accepted time before it
  std::int32_t message = -1;                      // message events: the codec's message index
  std::uint8_t len = 0;                           // message events: the frame's data bytes
  std::uint8_t missing = 0;                       // message events: bound signals the frame did not carry
  dsp::Channel channel = dsp::Channel::tiss_rpm;  // unexpected_value: the enumerated channel
  double value = 0.0;                             // unexpected_value: the decoded value
};

// Per bound message, what its frames failed to deliver (the rest are counted in diagnostics).
struct MessageHealth {
  std::uint64_t frames = 0;
  std::uint64_t dlc_mismatches = 0;       // data length differs from the DBC's
  std::uint64_t decode_failures = 0;      // frames that did not carry every bound signal
  std::uint64_t first_problem_frame = 0;  // ordinal, 0 = none
};

// Offline consumers that need an event's raw samples (the FRF) observe each analysed event with
// its captured window; the window is valid only during the call. The observer runs inside push()
// and finish(), so it must not throw; it may allocate, which keeps it off the daemon's real-time
// path. Off by default: then the cost is one null test per event, nothing per frame.
using EventWindowObserver = void (*)(void* context, const EventResult& result,
                                     const detect::EventWindow& window) noexcept;

// Offline consumers that want the grid itself (the run report's timeline) observe every row as
// the detector saw it (speeds as measured, each on its own shaft) with the gear tracked after it
// (0: none). Same contract as the event-window observer: inside push(), must not throw, may
// allocate; off by default.
using RowObserver = void (*)(void* context, const detect::DetectorRow& row, int gear) noexcept;

// The window signal the shuffle estimator reads for `s` (from the window's trigger on).
[[nodiscard]] detect::WindowSignal shuffle_window_signal(ShuffleSignal s) noexcept;

// The lash estimator's input for one TI event's window, as the pipeline builds it: TIS speed, the
// configured downstream speed (already TIS-plane in the window, with the event's count) and the
// prop-shaft torque divided by the event gear's ratio into `torque_scratch` (at least w.size
// long). False when one of them is not clean or the gear has no ratio: the lash is then skipped.
[[nodiscard]] bool lash_window(const PipelineConfig& config, const detect::EventWindow& w, const EventResult& r,
                               std::span<double> torque_scratch, estimate::LashWindow& out) noexcept;

// Offline consumers of the grid itself (the explainer's replay, which compares a recording with a
// simulation of it on one time base) observe every row the channel bank releases, before the
// detector sees it. Same contract as the event observer: inside push() and finish(), must not
// throw, may allocate; off by default (one null test per row).
using GridRowObserver = void (*)(void* context, const dsp::GridRow& row) noexcept;

class Pipeline {
 public:
  // Compiles the binding against `codec` (which must outlive the pipeline) and configures every
  // stage. Throws std::invalid_argument naming the channel and the missing message/signal, or
  // the invalid setting.
  Pipeline(const can::Codec& codec, const PipelineConfig& config);
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  void push(const can::CanFrame& frame) noexcept;
  // End of input: releases the remaining grid rows and settles the last events (with deferred
  // fits: queues them; poll() until fits_pending() is false to have them all).
  void finish() noexcept;

  // Deferred fits (config.deferred_fits > 0). run_deferred_fit() is the fit thread's: it fits
  // one queued event (false: none queued); it is the only member another thread may call, and
  // only one thread may call it. poll() applies the finished fits in event order (push() does
  // too); fits_pending() says whether any event is still being fitted.
  bool run_deferred_fit() noexcept;
  void poll() noexcept;
  [[nodiscard]] bool fits_pending() const noexcept { return submitted_ != applied_; }

  void set_event_window_observer(EventWindowObserver observer, void* context) noexcept {
    observer_ = observer;
    observer_context_ = context;
  }
  void set_row_observer(RowObserver observer, void* context) noexcept {
    row_observer_ = observer;
    row_observer_context_ = context;
  }
  void set_grid_row_observer(GridRowObserver observer, void* context) noexcept {
    grid_row_observer_ = observer;
    grid_row_observer_context_ = context;
  }

  bool pop_event(EventResult& out) noexcept { return events_.pop(out); }
  bool pop_window(VdvWindowResult& out) noexcept { return windows_.pop(out); }

  [[nodiscard]] rom::RomSnapshot rom() const noexcept { return rom_.snapshot(); }
  // Adds entries a previous run offered (its EventResults' rom_*_entry, in their order) to the
  // store, so it continues from what that run learned. Only before the first push(): later the
  // live events already shaped the statistics, whose result depends on order, so nothing is
  // added and 0 returned. Returns how many the store took (accepted or pending in its warm-up;
  // the rest were out of range, non-finite or outliers). Not counted in diagnostics(), which
  // describe this run's frames.
  std::size_t restore_rom(std::span<const rom::RomEntry> entries) noexcept;
  [[nodiscard]] PipelineDiagnostics diagnostics() const noexcept;
  [[nodiscard]] const PipelineConfig& config() const noexcept { return config_; }
  // The smallest non-zero change between two successive samples of a channel seen at least three
  // times so far and at least 5 % as often as the most frequent change (its resolution: a counted
  // speed's count, else about the DBC factor; a jump that only recurs, such as a log's seam or a
  // glitch, is not one); 0 if none.
  [[nodiscard]] double channel_step(dsp::Channel c) const noexcept;
  [[nodiscard]] double channel_cycle_s(dsp::Channel c) const noexcept;  // learned or nominal; 0 while unknown
  // One count of the lash's downstream speed in `gear` as an angle at the TIS plane (deg): the
  // step times the channel's sample period, projected (both wheels averaged: hypot(counts) / 2);
  // 0 when the step is under 0.2 % of the speed (not a count).
  [[nodiscard]] double downstream_count_deg(int gear) const noexcept;
  [[nodiscard]] bool present(dsp::Channel c) const noexcept { return config_.bank.present[dsp::index(c)]; }
  // Frame notices in push order (a fixed ring: when the owner does not drain it, new ones are
  // dropped and counted in diagnostics().notices_dropped).
  bool pop_notice(FrameNotice& out) noexcept { return notices_.pop(out); }
  [[nodiscard]] const can::Codec& codec() const noexcept { return *codec_; }
  // Indexed by the codec's message index; all zero for messages with no bound signal.
  [[nodiscard]] std::span<const MessageHealth> message_health() const noexcept { return message_health_; }
  // The first distinct ids the DBC does not know (up to unknown_id_sample_size), for a warning.
  static constexpr std::size_t unknown_id_sample_size = 8;
  [[nodiscard]] std::span<const std::uint32_t> unknown_id_sample() const noexcept {
    return {unknown_ids_.data(), unknown_id_count_};
  }
  // Timestamp of the first frame pushed (the origin of reported event times); 0 before any.
  [[nodiscard]] std::int64_t first_frame_ns() const noexcept { return first_frame_ns_; }

 private:
  struct RecentWindow {
    std::int64_t start_ns = 0;
    std::int64_t end_ns = 0;
    double vdv = 0.0;
    double twvdv = 0.0;
    bool valid = false;
  };

  void bind(const can::Codec& codec);
  void ingest(const can::CanFrame& frame, std::uint64_t ordinal) noexcept;
  void hold(const can::CanFrame& frame) noexcept;
  void drop_held_glitch() noexcept;
  void note_time_event(NoticeKind kind) noexcept;
  void note_message(std::int32_t message, const can::CanFrame& frame, std::size_t missing) noexcept;
  void note_unknown(const can::CanFrame& frame) noexcept;
  [[nodiscard]] bool map_value(std::size_t slot, double value, double& code) noexcept;
  void check_tcc(const dsp::GridRow& row) noexcept;
  void restart_segment() noexcept;
  void process_row(const dsp::GridRow& row) noexcept;
  void fill_detector_row(const dsp::GridRow& row) noexcept;
  void run_vdv(const dsp::GridRow& row) noexcept;
  struct FitFlags {
    bool shuffle_skipped = false;  // signal absent or invalid in the window
    bool lash_skipped = false;
    bool lag_skipped = false;
  };
  // An event waiting for, or done with, its fits on the fit thread: a copy of its window.
  struct FitSlot {
    EventResult result{};
    detect::EventWindow window{};
    std::vector<double> samples;  // window_signal_count x window_samples, the window's spans point here
    FitFlags flags{};
  };
  void handle_event() noexcept;
  void defer(const EventResult& r, const detect::EventWindow& w) noexcept;
  void apply(EventResult& r, const detect::EventWindow& w, const FitFlags& f) noexcept;
  void apply_done() noexcept;
  [[nodiscard]] FitFlags fit(const detect::EventWindow& w, EventResult& r) noexcept;
  void run_shuffle(const detect::EventWindow& w, EventResult& r, FitFlags& f) noexcept;
  [[nodiscard]] estimate::ShuffleEstimate estimate_shuffle(const detect::EventWindow& w, ShuffleSignal s) noexcept;
  void run_lash(const detect::EventWindow& w, EventResult& r, FitFlags& f) noexcept;
  void run_lag(const estimate::LashWindow& lw, EventResult& r, FitFlags& f) noexcept;
  [[nodiscard]] AlignmentDiagnostics alignment() const noexcept;
  void peak_hold(EventResult& r) const noexcept;

  PipelineConfig config_;
  const can::Codec* codec_ = nullptr;
  std::optional<can::SignalSelection> selection_;
  std::vector<dsp::Channel> slot_channel_;  // selection slot -> channel
  std::vector<double> slot_scale_;
  std::vector<double> slot_offset_;
  struct SlotMap {  // an enumerated channel's value map (n == 0: not enumerated)
    std::array<ValueCode, 32> entries{};
    std::uint8_t n = 0;
  };
  std::vector<SlotMap> slot_map_;
  std::vector<std::int64_t> slot_latency_ns_;
  // The distinct non-zero steps between successive samples, counted (a few slots; the least seen
  // gives way): a step seen three times is a resolution, a single odd one (a start-up) is not.
  struct StepTracker {
    static constexpr std::size_t slots = 8;
    double last = 0.0;
    bool any = false;
    std::array<double, slots> step{};
    std::array<std::uint32_t, slots> seen{};
  };
  std::array<StepTracker, dsp::channel_count> steps_{};
  void track_step(dsp::Channel c, double x) noexcept;
  static std::int64_t measured_at_ns(std::int64_t frame_ns, std::int64_t latency_ns) noexcept;
  std::vector<can::SlotValue> slot_values_;  // one frame's decoded bound signals

  dsp::ChannelBank bank_;
  detect::EventDetector detector_;
  detect::DetectorRow drow_{};
  estimate::ShuffleEstimator shuffle_;
  estimate::LashEstimator lash_;
  rom::RomStore rom_;
  dsp::TwvdvMeter twvdv_;
  dsp::TossdEstimator tossd_;
  bool seat_for_vdv_ = true;
  std::vector<double> lash_torque_;  // scratch: prop torque at the TIS plane
  estimate::LagEstimator lag_;
  std::vector<double> lag_relative_;  // scratch: TIS less the downstream speed (TIS plane)
  estimate::LagStats lag_stats_;      // the owner's, in event order

  std::array<RecentWindow, 16> recent_{};
  std::size_t recent_head_ = 0;
  std::int64_t first_row_ns_ = 0;
  bool have_row_ = false;
  std::int64_t newest_frame_ns_ = 0;
  std::int64_t first_frame_ns_ = 0;
  bool have_frame_ = false;

  FrameClock clock_;
  can::CanFrame held_{};
  std::uint64_t held_ordinal_ = 0;
  std::uint64_t current_ordinal_ = 0;  // of the frame being ingested
  OutputRing<FrameNotice> notices_;
  std::vector<MessageHealth> message_health_;
  std::array<std::uint32_t, unknown_id_sample_size> unknown_ids_{};  // bit 31: extended
  std::size_t unknown_id_count_ = 0;

  EventWindowObserver observer_ = nullptr;
  void* observer_context_ = nullptr;
  RowObserver row_observer_ = nullptr;
  void* row_observer_context_ = nullptr;
  GridRowObserver grid_row_observer_ = nullptr;
  void* grid_row_observer_context_ = nullptr;

  OutputRing<EventResult> events_;
  OutputRing<VdvWindowResult> windows_;
  PipelineDiagnostics diag_{};

  std::vector<FitSlot> slots_;                         // empty: fits run inline
  std::unique_ptr<rt::SpscRing<std::uint32_t>> jobs_;  // owner -> fit thread: slot indices
  std::unique_ptr<rt::SpscRing<std::uint32_t>> done_;  // fit thread -> owner
  std::uint64_t submitted_ = 0;                        // owner only
  std::uint64_t applied_ = 0;
};

}  // namespace dl::pipeline

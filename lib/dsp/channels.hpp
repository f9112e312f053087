// channels.hpp — the logical channels of the analysis and their joint resampling onto one grid.
//
// Design note. The pipeline works on fixed logical channels (issue 4 item 1), whatever the DBC
// calls them; binding them to DBC message/signal names is the decoder's job. ChannelBank keeps one
// ChannelResampler per channel and emits grid rows: a row for grid time t is released as soon as
// every present channel has a sample at or after t (so it can be interpolated), or when the newest
// input anywhere is `max_latency_s` past t (a silent channel then reads stale or held). Rows come
// out strictly in time order, one tick at a time; nothing is allocated after configure().
//
// Optional channels may be absent (`present == false`): they never hold rows back and always read
// invalid without being counted as stale. Discrete channels (gear, tcc_locked, drive_mode) are
// sample-and-hold; the rest are linear.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "dsp/resample.hpp"

namespace dl::dsp {

enum class Channel : std::uint8_t {
  pedal_pct,
  engine_torque_nm,
  engine_speed_rpm,
  tiss_rpm,
  toss_rpm,
  diff_speed_rpm,
  wheel_rl_rpm,
  wheel_rr_rpm,
  prop_torque_nm,
  gear,
  tcc_locked,
  seat_accel_x_g,
  vehicle_speed_kph,
  drive_mode,
};
inline constexpr std::size_t channel_count = 14;

[[nodiscard]] std::string_view channel_name(Channel c) noexcept;
[[nodiscard]] std::optional<Channel> channel_from_name(std::string_view name) noexcept;
[[nodiscard]] bool channel_is_discrete(Channel c) noexcept;
[[nodiscard]] constexpr std::size_t index(Channel c) noexcept { return static_cast<std::size_t>(c); }

struct GridRow {
  std::int64_t t_ns = 0;
  std::array<double, channel_count> value{};
  std::array<SampleStatus, channel_count> status{};
  [[nodiscard]] bool valid(Channel c) const noexcept {
    const SampleStatus s = status[index(c)];
    return s == SampleStatus::ok || s == SampleStatus::held;
  }
  [[nodiscard]] double operator[](Channel c) const noexcept { return value[index(c)]; }
};

struct ChannelBankConfig {
  double grid_rate_hz = 500.0;
  double max_latency_s = 0.25;  // a row waits at most this long (in input time) for slow channels
  std::array<ResamplerConfig, channel_count> channel{};
  std::array<bool, channel_count> present{};
};

// Defaults: every channel present, linear except the discrete ones.
[[nodiscard]] ChannelBankConfig default_channel_bank_config() noexcept;

class ChannelBank {
 public:
  // False when the grid rate or the latency is invalid (the previous configuration is kept).
  bool configure(const ChannelBankConfig& config) noexcept;

  // Feeds one decoded value. Inputs for an absent channel are ignored (counted in ignored()).
  void push(Channel c, std::int64_t t_ns, double value) noexcept;
  // A new time segment (the input's clock jumped): samples, grid and newest time are cleared, so
  // the next input starts the grid afresh with no rows for the jump; counters are kept.
  void restart() noexcept;
  // Releases the next due row into `row`; false when no row is due yet.
  [[nodiscard]] bool next_row(GridRow& row) noexcept;

  [[nodiscard]] const ResamplerCounters& counters(Channel c) const noexcept { return resampler_[index(c)].counters(); }
  [[nodiscard]] const ChannelResampler& resampler(Channel c) const noexcept { return resampler_[index(c)]; }
  [[nodiscard]] bool present(Channel c) const noexcept { return config_.present[index(c)]; }
  [[nodiscard]] std::uint64_t rows() const noexcept { return rows_; }
  [[nodiscard]] std::uint64_t ignored() const noexcept { return ignored_; }
  [[nodiscard]] double grid_rate_hz() const noexcept { return grid_.rate_hz(); }

 private:
  [[nodiscard]] bool due(std::int64_t tick_ns) const noexcept;

  ChannelBankConfig config_{};
  std::array<ChannelResampler, channel_count> resampler_{};
  AnalysisGrid grid_{};
  std::int64_t newest_ns_ = 0;
  std::int64_t max_latency_ns_ = 0;
  bool any_input_ = false;
  std::uint64_t rows_ = 0;
  std::uint64_t ignored_ = 0;
};

}  // namespace dl::dsp

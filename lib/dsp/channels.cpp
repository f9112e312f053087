// channels.cpp — channel names and the multi-channel grid release rule.
#include "dsp/channels.hpp"

#include <cmath>

namespace dl::dsp {

namespace {

constexpr std::array<std::string_view, channel_count> names{
    "pedal_pct",      "engine_torque_nm", "engine_speed_rpm",  "tiss_rpm",       "toss_rpm",
    "diff_speed_rpm", "wheel_rl_rpm",     "wheel_rr_rpm",      "prop_torque_nm", "gear",
    "tcc_locked",     "seat_accel_x_g",   "vehicle_speed_kph", "drive_mode",
};

}  // namespace

std::string_view channel_name(Channel c) noexcept {
  const std::size_t i = index(c);
  return i < channel_count ? names[i] : std::string_view{"?"};
}

std::optional<Channel> channel_from_name(std::string_view name) noexcept {
  for (std::size_t i = 0; i < channel_count; ++i) {
    if (names[i] == name) return static_cast<Channel>(i);
  }
  return std::nullopt;
}

bool channel_is_discrete(Channel c) noexcept {
  return c == Channel::gear || c == Channel::tcc_locked || c == Channel::drive_mode;
}

ChannelBankConfig default_channel_bank_config() noexcept {
  ChannelBankConfig cfg;
  for (std::size_t i = 0; i < channel_count; ++i) {
    cfg.present[i] = true;
    cfg.channel[i].interpolation =
        channel_is_discrete(static_cast<Channel>(i)) ? Interpolation::hold : Interpolation::linear;
  }
  return cfg;
}

bool ChannelBank::configure(const ChannelBankConfig& config) noexcept {
  if (!(config.max_latency_s >= 0.0 && config.max_latency_s < 3600.0)) return false;
  AnalysisGrid grid;
  if (!grid.configure(config.grid_rate_hz)) return false;
  config_ = config;
  grid_ = grid;
  for (std::size_t i = 0; i < channel_count; ++i) resampler_[i].configure(config.channel[i]);
  max_latency_ns_ = std::llround(config.max_latency_s * 1e9);
  newest_ns_ = 0;
  any_input_ = false;
  rows_ = 0;
  ignored_ = 0;
  return true;
}

void ChannelBank::push(Channel c, std::int64_t t_ns, double value) noexcept {
  const std::size_t i = index(c);
  if (i >= channel_count || !config_.present[i]) {
    ++ignored_;
    return;
  }
  resampler_[i].push(t_ns, value);
  if (!any_input_ || t_ns > newest_ns_) newest_ns_ = t_ns;
  any_input_ = true;
}

void ChannelBank::restart() noexcept {
  grid_.restart();
  for (auto& r : resampler_) r.clear();
  newest_ns_ = 0;
  any_input_ = false;
}

bool ChannelBank::due(std::int64_t tick_ns) const noexcept {
  if (newest_ns_ < tick_ns) return false;
  if (newest_ns_ - tick_ns >= max_latency_ns_) return true;
  for (std::size_t i = 0; i < channel_count; ++i) {
    if (!config_.present[i]) continue;
    const ChannelResampler& r = resampler_[i];
    if (r.empty() || r.newest_ns() < tick_ns) return false;
  }
  return true;
}

bool ChannelBank::next_row(GridRow& row) noexcept {
  if (!any_input_) return false;
  const std::int64_t tick = grid_.peek(newest_ns_);
  if (!due(tick)) return false;
  row.t_ns = tick;
  for (std::size_t i = 0; i < channel_count; ++i) {
    if (!config_.present[i]) {
      row.value[i] = 0.0;
      row.status[i] = SampleStatus::no_data;
      continue;
    }
    const ResampledValue v = resampler_[i].at(tick);
    row.value[i] = v.valid() ? v.value : 0.0;
    row.status[i] = v.status;
  }
  grid_.advance();
  ++rows_;
  return true;
}

}  // namespace dl::dsp

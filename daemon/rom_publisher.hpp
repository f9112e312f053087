// rom_publisher.hpp — the ROM store onto the bus: publish gate -> DBC encoder (counter + CRC) ->
// the output thread's ring; and one drivability frame per event.
//
// Design note. Runs on the processing thread, so it never blocks and allocates nothing per call
// after construction, except its log lines (one per item sent or withheld-reason change, rare by
// construction: the gate sends an item only when it moved or its refresh is due). Frames carry
// the data time they were decided at, so a replay's output log lines up with its input. A
// withheld item is logged when its reason changes, not every period, so the log says "gear 4 TI
// withheld: n 2 < 3" once and then "gear 4 TI published" when it passes.
#pragma once

#include <array>
#include <cstdint>

#include "daemon/daemon_config.hpp"
#include "daemon/frame_output.hpp"
#include "pipeline/pipeline.hpp"
#include "rom/publish_gate.hpp"
#include "rom/rom_frames.hpp"

namespace dl::daemon {

struct PublisherStats {
  std::uint64_t rom_frames = 0;
  std::uint64_t event_frames = 0;
  std::uint64_t items_published = 0;
  std::uint64_t withdrawals = 0;
  std::uint64_t output_drops = 0;  // the output ring was full
};

class RomPublisher {
 public:
  // Throws std::invalid_argument when the ROM DBC lacks a message or signal the encoder needs.
  RomPublisher(const PublishSettings& settings, FrameOutput& output);
  // Processing thread: every publish period (data time).
  void tick(const rom::RomSnapshot& rom, std::int64_t now_ns) noexcept;
  void event(const pipeline::EventResult& r, std::int64_t now_ns) noexcept;
  // SIGHUP: new thresholds (throws std::invalid_argument on an unusable one; the old ones stay).
  void reconfigure(const rom::PublishGateConfig& gate);
  [[nodiscard]] const PublisherStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const rom::PublishGate& gate() const noexcept { return gate_; }

 private:
  void send(const rom::PublishItem& item, const rom::RomSnapshot& rom, std::int64_t now_ns) noexcept;
  void push(can::CanFrame& f, std::int64_t now_ns) noexcept;
  void log_reasons() noexcept;

  FrameOutput& output_;
  bool events_;
  rom::RomFrameEncoder encoder_;
  rom::PublishGate gate_;
  std::array<rom::PublishItem, rom::PublishGate::item_count> due_{};
  std::array<rom::Withheld, rom::PublishGate::item_count> last_reason_{};
  std::array<bool, rom::PublishGate::item_count> reason_logged_{};
  std::array<std::array<double, 3>, rom::PublishGate::item_count> logged_{};  // figures of the last info line
  PublisherStats stats_{};
};

// What the encoder needs from the settings (remaps by message name).
[[nodiscard]] rom::RomFramesConfig frames_config(const PublishSettings& settings);

}  // namespace dl::daemon

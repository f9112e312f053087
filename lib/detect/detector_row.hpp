// detector_row.hpp — what the event detector takes per grid row, and what it counts.
//
// Design note. The row is the only input the detector and its parts see; the counters are the
// only record of what they rejected or could not compute (STYLE habit 8). Both are plain values
// shared by the parts, so a part counts into the one DetectorCounters the detector reports.
#pragma once

#include <array>
#include <cstdint>

#include "detect/event.hpp"

namespace dl::detect {

// One grid row as measured. The speeds are each on their own shaft: tos_rpm the transmission
// output, diff_rpm the differential's ring gear, wheel_rpm the mean rear wheel. The detector
// projects them onto the TIS plane itself (GearTracker::project), with the gear it tracks, so
// its windows hold TIS-plane speeds (see event.hpp) and the ratio check sees the measured TOS.
struct DetectorRow {
  std::int64_t t_ns = 0;
  std::array<double, window_signal_count> value{};  // read only where valid
  std::array<bool, window_signal_count> valid{};
  int gear_channel = 0;  // as reported (0 when invalid)
  bool gear_channel_valid = false;
  int tcc_state = -1;  // TCM lock-up state 0 open, 1 slipping, 2 locked; -1 unknown
};

struct DetectorCounters {
  std::uint64_t rows = 0;
  std::uint64_t rows_without_trigger = 0;  // trigger source invalid on that row
  std::uint64_t triggers_ti = 0;
  std::uint64_t triggers_to = 0;
  std::uint64_t triggers_sb = 0;
  std::uint64_t events = 0;  // completed and handed on
  std::uint64_t rejected_no_gear = 0;
  std::uint64_t rejected_shift = 0;      // gear change near or inside the window
  std::uint64_t rejected_ratio = 0;      // TIS/TOS left the gear ratio inside the window
  std::uint64_t rejected_busy = 0;       // every capture slot in use
  std::uint64_t rejected_truncated = 0;  // the input ended before a TI/SB could be told apart
  std::uint64_t truncated_events = 0;    // emitted with a window the input cut short
  std::uint64_t gear_changes = 0;
  std::uint64_t gear_unknown_rows = 0;       // no valid gear source: the last gear was held
  std::uint64_t gear_reported_rows = 0;      // a driving gear taken from the gear channel
  std::uint64_t gear_inferred_rows = 0;      // a driving gear inferred from TIS/TOS
  std::uint64_t gear_out_of_range_rows = 0;  // the gear channel said something outside 0..max_gears
  std::uint64_t windows_with_invalid = 0;    // completed with invalid samples in some signal
  std::uint64_t filter_failures = 0;         // a zero-phase filter refused a window (metric invalid)
};

}  // namespace dl::detect

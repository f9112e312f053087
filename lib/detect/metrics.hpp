// metrics.hpp — the per-event metrics of Ch. 2.3, each a function of one captured window.
//
// Design note. Every metric reads the window (EventWindow: raw signals, TIS plane), the settings
// and the event's type, and writes its fields of the Event; a metric whose signal is absent, has
// more than `max_invalid_samples` invalid samples or was refused by a filter stays invalid
// (STYLE habit 5). Most look at the `metric_window_s` after the trigger (the dissertation's
// truncation):
//  - shuffle: zero-phase band-passed (shuffle band) peak-to-peak speeds and seat acceleration;
//  - torque: 10-90 % ramp rates and the extreme of the low-passed CAN and prop-shaft torques;
//  - slip: slip factor (Eq. 10) and engine flare (Eq. 16) with the locked / controlled-slip /
//    open class (the TCM's state when engine speed is missing);
//  - lash: crossings of the low-passed prop-shaft torque through its flat near-zero region
//    (Fig. 12; negative-to-positive impacts at the differential, positive-to-negative at the
//    transmission, Fig. 14-15) and where the first one after the trigger ends the forced part;
//  - onset: where the free decay can begin (torque settled, lash crossed, clutch relocked).
// The onset uses the lash contact, so lash_metrics runs first. None allocates; all are noexcept.
#pragma once

#include <cstddef>
#include <cstdint>

#include "detect/detector_config.hpp"
#include "detect/event.hpp"
#include "detect/window_filters.hpp"

namespace dl::detect {

// What every metric reads besides its window.
struct MetricContext {
  const DetectorConfig& config;
  WindowFilters& filters;
  std::uint64_t& filter_failures;
};

void shuffle_metrics(const EventWindow& w, MetricContext m, Event& e) noexcept;
void torque_metrics(const EventWindow& w, MetricContext m, Event& e) noexcept;
// tcc_min: the least-locked TCM state seen in the window (-1 none), used without engine speed.
void slip_metrics(const EventWindow& w, MetricContext m, int tcc_min, Event& e) noexcept;
// False when the prop-shaft torque is unusable (then `contact` is left as it is); otherwise
// `contact` is the index of the first crossing at or after the trigger (SB: its release), 0 none.
bool lash_metrics(const EventWindow& w, MetricContext m, Event& e, std::size_t& contact) noexcept;
// The onset index (see EventWindow::onset); also sets e.onset_ns and e.relocked.
[[nodiscard]] std::size_t onset_metric(const EventWindow& w, MetricContext m, std::size_t contact, Event& e) noexcept;

}  // namespace dl::detect

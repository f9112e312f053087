#include "detect/event_detector.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "detect/metrics.hpp"

namespace dl::detect {

void EventDetector::configure(const DetectorConfig& config, const std::array<bool, window_signal_count>& present) {
  const std::vector<std::string> problems = validate(config);
  if (!problems.empty()) {
    std::string all = "detector configuration:";
    for (const auto& s : problems) all += " " + s + ";";
    throw std::invalid_argument(all);
  }
  config_ = config;
  captures_.configure(config, present);
  filters_.configure(config, captures_.window_samples());
  trigger_.configure(config);
  stab_.configure(config.sb_max_s);
  gear_.configure(config);
  completed_capture_ = nullptr;
  counters_ = {};
}

bool EventDetector::process(const DetectorRow& measured) noexcept {
  release_completed();
  ++counters_.rows;
  now_ns_ = measured.t_ns;
  // Projected with the gear known before this row: the row's own TIS/TOS only update it after,
  // and the gear is tracked (and the ratio checked) on the measured TOS.
  DetectorRow row = measured;
  gear_.project(row);
  captures_.hold(row);
  gear_.track(measured, counters_);
  const TriggerStep step = trigger_.step(row);
  if (step.ok) {
    on_edge(step.edge);
  } else {
    ++counters_.rows_without_trigger;
  }
  append(row);
  captures_.remember(row);
  settle(row.t_ns);
  return emit_ready(false);
}

bool EventDetector::finish() noexcept {
  release_completed();
  settle(now_ns_);
  // A rise younger than sb_max_s at the end of the input cannot be told TI or SB: its type is unknown.
  if (const std::uint64_t id = stab_.drop(); id != 0) {
    if (Capture* c = captures_.find(id)) {
      ++counters_.rejected_truncated;
      c->active = false;
    }
  }
  // Windows the input cut short are still events: they go out with what they hold (metrics
  // over the shorter span, estimators may refuse them as too short), flagged truncated.
  return emit_ready(true);
}

void EventDetector::restart() noexcept {
  release_completed();
  trigger_.restart();
  stab_.restart();
  gear_.restart();
  captures_.restart();
}

// The window handed on with the last event stays readable until the next call; then it is free.
void EventDetector::release_completed() noexcept {
  if (completed_capture_ == nullptr) return;
  completed_capture_->active = false;
  completed_capture_ = nullptr;
}

// ---- trigger and stab rule ----

void EventDetector::on_edge(const Edge& edge) noexcept {
  if (edge.direction > 0) on_rise(edge.t_ns);
  if (edge.direction < 0) on_fall(edge.t_ns);
}

void EventDetector::on_rise(std::int64_t t_ns) noexcept {
  settle(t_ns);
  const std::uint64_t id = stab_.rise(t_ns);
  start_capture(EventType::ti, t_ns, id);
}

void EventDetector::on_fall(std::int64_t t_ns) noexcept {
  if (const std::uint64_t id = stab_.stab(t_ns); id != 0) {
    ++counters_.triggers_sb;
    if (Capture* c = captures_.find(id)) {
      c->event.type = EventType::sb;
      c->event.release_ns = t_ns;
      c->release = c->size;  // the current row, appended next, is the first after the crossing
      c->settled = true;
    }
    return;
  }
  settle(t_ns);
  ++counters_.triggers_to;
  start_capture(EventType::to, t_ns, stab_.number());
}

void EventDetector::settle(std::int64_t now_ns) noexcept {
  const std::uint64_t id = stab_.settle(now_ns);
  if (id == 0) return;
  ++counters_.triggers_ti;
  if (Capture* c = captures_.find(id)) c->settled = true;
}

// ---- capture ----

void EventDetector::start_capture(EventType type, std::int64_t t_ns, std::uint64_t id) noexcept {
  if (!gear_.accepts(t_ns, counters_)) return;
  Capture* c = captures_.open(now_ns_);
  if (c == nullptr) {
    ++counters_.rejected_busy;
    return;
  }
  c->settled = type == EventType::to;
  c->event.id = id;
  c->event.type = type;
  c->event.source = trigger_.source();
  c->event.t_ns = t_ns;
  c->event.gear = gear_.gear();
}

void EventDetector::append(const DetectorRow& row) noexcept {
  for (Capture& c : captures_.windows()) {
    if (!c.active || c.size >= window_samples()) continue;
    if (!gear_.holds(c.event.gear, c.mismatch_run, counters_)) {
      c.active = false;
      continue;
    }
    captures_.append(c, row);
  }
}

bool EventDetector::emit_ready(bool partial) noexcept {
  for (Capture& c : captures_.windows()) {
    if (!c.active || !c.settled || (c.size < window_samples() && !partial) || c.size <= c.trigger) continue;
    c.event.truncated = c.size < window_samples();
    if (c.event.truncated) ++counters_.truncated_events;
    compute_metrics(c);
    completed_ = c.event;
    bool any_invalid = false;
    for (std::size_t s = 0; s < window_signal_count; ++s) {
      any_invalid = any_invalid || (completed_window_.present[s] && c.invalid[s] > 0);
    }
    if (any_invalid) ++counters_.windows_with_invalid;
    ++counters_.events;
    completed_capture_ = &c;
    return true;
  }
  return false;
}

void EventDetector::compute_metrics(Capture& c) noexcept {
  EventWindow& w = completed_window_;
  captures_.view(c, w);
  const MetricContext m{config_, filters_, counters_.filter_failures};
  shuffle_metrics(w, m, c.event);
  torque_metrics(w, m, c.event);
  slip_metrics(w, m, c.tcc_min, c.event);
  lash_metrics(w, m, c.event, c.contact);
  c.onset = onset_metric(w, m, c.contact, c.event);
  w.onset = c.onset;
}

}  // namespace dl::detect

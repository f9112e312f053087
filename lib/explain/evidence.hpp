// evidence.hpp — what shows the fit improve: the worst held-out events, recorded against the
// replay before and after the added physics, and their residual spectra (issue 10 step 4).
//
// The worst events are the held-out ones whose residual was largest under the vehicle file as
// given (the base model of select.hpp), scored over the compared channels as the selection
// scores them (each channel's residual over its base rms). Traces are decimated to about
// `rate_hz` by block means; spectra are the amplitude spectra (Hann window, mean removed) of the
// residual of one channel, before and after, from Eigen's FFT.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "explain/replay.hpp"
#include "explain/select.hpp"

namespace dl::explain {

struct TracePlot {
  std::string channel;
  std::vector<double> recorded, before, after;  // on `t_s`; NaN where absent
};

struct ResidualSpectrum {
  std::string channel;
  std::vector<double> freq_hz, before, after;  // amplitude, the channel's unit
};

struct EventEvidence {
  std::size_t event = 0;  // index into Replayer::events()
  detect::EventType type = detect::EventType::ti;
  int gear = 0;
  double t_event_s = 0.0;  // the trigger, from the recording's first grid row
  double score_before = 0.0, score_after = 0.0;
  std::vector<double> t_s;  // from the trigger
  std::vector<TracePlot> traces;
  std::vector<ResidualSpectrum> spectra;
};

struct EvidenceOptions {
  std::size_t events = 3;
  double rate_hz = 100.0;
  double pre_s = 0.5;
  double post_s = 3.0;
};

[[nodiscard]] std::vector<EventEvidence> worst_heldout_events(const Replayer& replayer, const Selection& selection,
                                                              const EvidenceOptions& options = {});

}  // namespace dl::explain

// twin_side.hpp — how the replay reads the twin's own frames when the recording is not in the
// twin's DBC (a foreign vehicle, another logger, another DBC).
//
// Design note. The replay compares two recordings channel by channel on one grid: the vehicle's,
// read with the user's analyzer file, and the twin's simulation of it. The twin can only write
// its own DBC (twin/recorder.cpp binds the signals of dbc/vehicle.dbc by name). When the user's
// DBC carries those signals, the simulation is encoded in it and read with the user's bindings,
// as it always was, so the two sides share every scaling and latency. Otherwise the simulation is
// written in the twin's DBC and read with the twin's own channel map over the user's analysis
// settings (grid, filters, detector, ratios: everything but the bindings), each channel placed
// at its measurement time from what the twin knows of its own sensors (a counted speed half a
// cycle late, an edge-timed one on time, the strain bridge by its filter's group delay). The user
// declares the latencies of their own sensors in their file; the two sides then meet on the
// physical quantities at the TIS plane, which is all the comparison needs.
#pragma once

#include <string>
#include <vector>

#include "can/dbc.hpp"
#include "pipeline/pipeline_config.hpp"
#include "twin/params.hpp"

namespace dl::explain {

// The signals the twin's recorder needs to find in a DBC to write a recording in it (cyclic as
// the sensors time the messages); empty when every one is carried (twin::recorder_missing_signals).
[[nodiscard]] std::vector<std::string> missing_twin_signals(const can::Database& dbc,
                                                            const twin::SensorsSection& sensors = {});

// The analyzer configuration that reads the twin's frames written in `twin_dbc_path`: the
// recording side's settings with the twin's channel bindings, only for the channels the recording
// side binds (what is not measured on the vehicle is not compared). Throws config::ConfigError
// naming the file when the DBC is not the twin's.
[[nodiscard]] pipeline::AnalyzerConfig twin_side_config(const pipeline::AnalyzerConfig& recording_side,
                                                        const std::string& twin_dbc_path,
                                                        const twin::SensorsSection& sensors);

}  // namespace dl::explain

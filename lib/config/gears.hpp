// gears.hpp — the largest number of forward gears any stage handles.
//
// Design note. The detector's ratio table, the per-gear statistics and ROM, the FRF bank, the
// twin's per-gear parameters and the analyzer's vehicle block all size their per-gear arrays from
// this one constant (the dissertation's pickup has ten; a vehicle with fewer fills gears 1..N).
// It lives in lib/config, which depends on nothing of the project, so every stage may see it.
#pragma once

namespace dl::config {

inline constexpr int max_gears = 10;

}  // namespace dl::config

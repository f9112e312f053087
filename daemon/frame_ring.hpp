// frame_ring.hpp — the ring that carries CAN frames from the reader thread to the pipeline.
#pragma once

#include "can/can_frame.hpp"
#include "rt/spsc_ring.hpp"

namespace dl::daemon {

// The ring is generic (lib/rt knows nothing of CAN); the daemon, where the threads live, binds it
// to frames.
using FrameRing = rt::SpscRing<can::CanFrame>;

}  // namespace dl::daemon

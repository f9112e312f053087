// frame_ring.hpp — the ring that carries CAN frames from the reader thread to the pipeline.
#pragma once

#include "can/can_frame.hpp"
#include "rt/spsc_ring.hpp"

namespace dl::rt {

using FrameRing = SpscRing<can::CanFrame>;

}  // namespace dl::rt

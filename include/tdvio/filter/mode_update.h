// What one filter mode's update with one frame returns to the Estimator (the shared part
// of the Estimator propagates, defers and initialises; the modes only update).
#pragma once

#include "tdvio/filter/estimator.h"

namespace tdvio {

struct ModeUpdate {
  FrameStatus status = FrameStatus::kNoUpdate;  ///< kUpdated or kNoUpdate
  ObservationCounts observations;
  MsckfCounters msckf;  ///< MSCKF mode: tracks of this frame (zero in map mode)
  int linearisations = 0;  ///< MSCKF: linearisations of this frame's update (0: none)
};

}  // namespace tdvio

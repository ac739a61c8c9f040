// Board observations from images for the offline tools (tdvio_tdicp --target): every frame's
// PNG through the AprilGrid front end (pipeline/image_frontend.h), the target's corners as
// the dataset's landmarks (board frame, id = 4 * tag + corner).
#pragma once

#include "tdvio/core/calibration.h"
#include "tdvio/core/dataset.h"
#include "tdvio/frontend/aprilgrid_target.h"

namespace tdvio {

struct BoardDetectionCounts {
  int frames_detected = 0, frames_failed = 0;
};

/// Replaces each frame's features with the detected corners (frames whose image cannot be
/// used keep none and are counted) and dataset->landmarks with the target's corners.
/// Throws InputError when the dataset has no images.
BoardDetectionCounts DetectBoardCorners(Dataset* dataset, const CameraIntrinsics& intrinsics,
                                        const AprilGridTarget& target);

}  // namespace tdvio

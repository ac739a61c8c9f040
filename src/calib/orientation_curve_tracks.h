// The tracks source curve of TD-ICP (issue #14; no board, for VIO): each frame's rotation
// from its feature tracks, measured against a keyframe (calib/two_view_rotation.h) and
// chained into R_W_C with W the first keyframe's camera frame, with the covariance of the
// chain growing by one relative rotation per keyframe. A frame whose rotation cannot be
// measured is left out; after max_skipped_frames in a row the chain breaks, and the longest
// chain (in time) is the curve. Derivation: docs/math/tdicp.md
// ("Tracks source curve").
#pragma once

#include <vector>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/types.h"
#include "camera/camera_model.h"

namespace tdvio {

struct TracksCurve {
  OrientationCurve curve;      ///< rho of R_W_C per frame of the longest chain, stamped t_cam
  int frames_used = 0;         ///< in the curve
  int keyframes = 0;           ///< of the curve's chain
  int steps_essential = 0, steps_rotation_only = 0;  ///< over the curve's frames
  int chains = 0;              ///< chains in the window (1 + breaks)
  int frames_skipped = 0;      ///< frames left out of the curve's chain
};

TracksCurve BuildTracksCurve(const CameraModel& camera, const std::vector<CameraFrame>& frames,
                             const TdIcpTracksOptions& options);

}  // namespace tdvio

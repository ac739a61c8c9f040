// EKF-SLAM mode of the Estimator (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md,
// "Integration"): landmarks in the state, with td and the extrinsics estimated online. Per
// frame, with the state at the frame's IMU time t_cam + td_hat:
//  1. the observations of landmarks in the state update the filter directly (eq. 24-26 with
//     H^SLAM, update/slam_updater.h);
//  2. a clone of the IMU pose is augmented (as in the MSCKF: the window of the delayed
//     initialisation), with the IMU's first estimate;
//  3. the other features extend the MSCKF tracks (filter/msckf_mode.h, shared);
//  4. temporary landmarks not seen in this frame are marginalised; persistent ones (seen in
//     slam.persistent_min_observations frames) stay until the cap needs their room;
//  5. candidates: tracks still tracked that reached the track length (hybrid) or
//     slam.init_observations (pure EKF-SLAM), up to slam.max_landmarks;
//  6. their delayed initialisation from the window's triangulation, if well conditioned
//     (slam.max_init_relative_sigma);
//  7. hybrid (slam.hybrid), and the first window of both: the other ended tracks are MSCKF
//     constraints (the MSCKF mode's update, shared); pure: tracked on or dropped;
//  8. the oldest clones beyond the window are marginalised.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/msckf_mode.h"
#include "state/state.h"
#include "update/slam_updater.h"

namespace tdvio {

class SlamMode : public MsckfMode {
 public:
  /// Throws InputError if the options or the intrinsics are invalid.
  SlamMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics);

  ModeUpdate Update(State* state, const CameraFrame& frame, const FrameContext& ctx) override;
  std::unique_ptr<EstimatorMode> Fresh() const override;

  /// Landmarks seen in at least slam.persistent_min_observations frames.
  bool persistent(int64_t feature_id) const;

 private:
  struct Seen {
    int frames = 0;           ///< frames the landmark (and its track before) was seen in
    int64_t last_t_ns = 0;    ///< camera stamp of the last one
  };
  /// Marginalises the temporary landmarks not seen at t_cam_ns.
  void MarginalizeLostTemporary(State* state, int64_t t_cam_ns);
  /// Marginalises the persistent landmark unseen the longest (false: none out of view).
  bool EvictOldestUnseen(State* state, int64_t t_cam_ns);

  EstimatorOptions given_;  ///< the options as given (Fresh)
  SlamOptions slam_;
  SlamUpdater slam_updater_;
  int init_length_;         ///< observations a track needs to become a landmark
  std::map<int64_t, Seen> seen_;  ///< by feature id, for the landmarks in the state
};

}  // namespace tdvio

// MSCKF mode of the Estimator (Li & Mourikis 2014 sec. 5.2; docs/math/msckf.md,
// "Integration"): per frame, once the Estimator has propagated the state to the frame's
// IMU time t_cam + td_hat, augment a clone there (eq. 36-37), extend the feature tracks,
// update with the tracks that ended (lost, or msckf.max_track_length long), then
// marginalise the oldest clones beyond msckf.max_clones. The first update waits for a full
// window (msckf.defer_first_update; docs/math/msckf.md, "First window").
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/filter/mode_update.h"
#include "tdvio/state/state.h"
#include "tdvio/update/msckf_updater.h"

namespace tdvio {

/// The updater options of the Estimator's msckf section (pixel sigma 0 -> update.pixel_sigma_px).
MsckfOptions ToMsckfOptions(const EstimatorOptions& options);

class MsckfMode {
 public:
  /// Throws InputError if the msckf options or the intrinsics are invalid.
  MsckfMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics);

  /// The state must be at the frame's IMU time (w_I: bias-corrected rate there). Non-finite
  /// pixels are dropped and counted. Throws FilterError from the update (the Estimator
  /// stops); the clone is augmented by then.
  ModeUpdate ProcessFrame(State* state, const CameraFrame& frame, const Eigen::Vector3d& w_I_rad_s);

  const MsckfCounters& counters() const { return updater_.counters(); }
  size_t live_tracks() const { return tracks_.size(); }
  /// MSCKF updates applied so far.
  int updates_done() const { return updates_done_; }

 private:
  int max_clones_;
  bool defer_first_update_;
  int first_update_clones_;  ///< clones the deferred first update waits for
  bool first_update_done_ = false;
  int iterated_updates_;    ///< msckf.iterated_updates
  int update_iterations_;   ///< msckf.update_iterations
  double iterate_min_correction_sigma_;  ///< msckf.iterate_min_correction_sigma
  double iterate_linear_tolerance_sigma_;  ///< msckf.iterate_linear_tolerance_sigma
  int reanchor_keep_gauge_;                ///< msckf.reanchor_keep_gauge
  int max_step_halvings_;                  ///< msckf.max_step_halvings
  int updates_done_ = 0;    ///< MSCKF updates so far
  std::vector<MsckfTrack> deferred_;  ///< tracks ended before the window was first full
  MsckfUpdater updater_;
  MsckfTrackCollector tracks_;
};

}  // namespace tdvio

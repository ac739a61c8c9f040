// MSCKF mode of the Estimator (Li & Mourikis 2014 sec. 5.2; docs/math/msckf.md,
// "Integration"): per frame, once the Estimator has propagated the state to the frame's
// IMU time t_cam + td_hat, augment a clone there (eq. 36-37), extend the feature tracks,
// update with the tracks that ended (lost, or msckf.max_track_length long), then
// marginalise the oldest clones beyond msckf.max_clones. The first update waits for a full
// window (msckf.defer_first_update; docs/math/msckf.md, "First window").
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/estimator_mode.h"
#include "state/state.h"
#include "update/msckf_updater.h"

namespace tdvio {

/// The MSCKF's pixel noise: msckf.pixel_sigma_px, or update.pixel_sigma_px when that is 0.
double MsckfPixelSigmaPx(const EstimatorOptions& o);

class MsckfMode : public EstimatorMode {
 public:
  /// Throws InputError if the msckf options or the intrinsics are invalid. The updater's
  /// pixel sigma is msckf.pixel_sigma_px, or update.pixel_sigma_px when that is 0.
  MsckfMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics);

  /// The IMU at rest (filter/static_init.h, options.init).
  bool StaticGuess(const CameraFrame& frame, int64_t t_ns, const ImuBuffer& imu,
                   const CameraImuCalibration& calib, InitGuess* guess, std::string* why,
                   const Eigen::Matrix3d* known_R_G_B) override;
  /// The clone window starts with the initialising frame.
  bool UpdatesInitialFrame() const override { return true; }
  /// A clone per frame.
  bool NeedsDistinctTimes() const override { return true; }
  bool UsesFirstEstimates() const override { return options_.msckf.use_fej; }
  int FirstWindowFrames() const override;
  int full_check_interval() const override { return options_.msckf.full_check_interval; }

  /// The state must be at the frame's IMU time (w_I: bias-corrected rate there). Non-finite
  /// pixels are dropped and counted. Throws FilterError from the update (the Estimator
  /// stops); the clone is augmented by then.
  ModeUpdate Update(State* state, const CameraFrame& frame, const FrameContext& ctx) override;
  /// MSCKF updates applied so far.
  int updates_done() const override { return updates_done_; }
  bool first_update_attempted() const override {
    return updates_done_ > 0 || first_update_done_;
  }
  std::unique_ptr<EstimatorMode> Fresh() const override;

  const MsckfCounters& counters() const { return updater_.counters(); }
  size_t live_tracks() const { return tracks_.size(); }

 protected:
  // The steps of Update, shared with the SLAM mode (filter/slam_mode.h).
  /// The frame's finite observations (the others counted in out->observations.non_finite).
  static std::vector<FeatureObservation> FiniteFeatures(const CameraFrame& frame,
                                                        ModeUpdate* out);
  /// Extends the tracks with the frame's features (the clone of t_cam_ns augmented) and
  /// returns those that end, with the first window's deferral.
  std::vector<MsckfTrack> EndedTracks(State* state, int64_t t_cam_ns,
                                      const std::vector<FeatureObservation>& features);
  /// The MSCKF update with the ended tracks (iterated, FEJ re-anchoring), adding its counts
  /// and status to *out.
  void UpdateWithTracks(State* state, const std::vector<MsckfTrack>& ended, ModeUpdate* out);
  /// Marginalises the oldest clones beyond msckf.max_clones.
  void MarginalizeOldClones(State* state);

  EstimatorOptions options_;
  int updates_done_ = 0;    ///< MSCKF updates so far (the SLAM mode counts its own too)
  MsckfUpdater updater_;
  MsckfTrackCollector tracks_;

 private:
  int first_update_clones_;  ///< clones the deferred first update waits for
  bool first_update_done_ = false;
  std::vector<MsckfTrack> deferred_;  ///< tracks ended before the window was first full
};

}  // namespace tdvio

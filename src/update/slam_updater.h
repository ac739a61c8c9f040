// SLAM updater (Li & Mourikis 2014 sec. 5.1; docs/math/slam.md): the observations of
// landmarks in the state update the filter directly, with H^SLAM over the IMU pose at
// t + td_hat, the extrinsics, td (eq. 26) and the landmark (update/slam_measurement.h), each
// observation gated (chi-square, 2 dof) and all of a frame in one StateHelper::EkfUpdate. New
// landmarks are initialised delayed from a track over the clone window: the track is
// linearised as by the MSCKF (update/msckf_linearization.h, the same FEJ / OC treatment), its
// 3 feature rows initialise the landmark (StateHelper::InitializeLandmark) and its null-space
// rows are an ordinary MSCKF-like update.
//
// Consistency: with jacobians = oc the rows of one observation are made orthogonal to the
// gauge (translation, yaw about G's z) at the IMU's first estimate and the landmark's first
// estimate (ApplyObservabilityConstraint with the IMU pose as the one "clone"); with fej they
// are evaluated there. td and the extrinsics have zero gauge rows.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/update/update_counters.h"
#include "tdvio/update/update_options.h"
#include "camera/camera_model.h"
#include "state/state.h"
#include "update/msckf_tracks.h"

namespace tdvio {

/// One observation of a landmark in the current frame.
struct SlamObservation {
  int64_t feature_id = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
};

/// Outcome of a landmark initialisation from one track.
enum class LandmarkInitStatus {
  kInitialized = 0,
  kLinearizationFailed,  ///< too short, triangulation or projection failed (not counted)
  kGated,                ///< the null-space rows failed the chi-square gate
  kPoorlyConditioned,    ///< low parallax: position sigma beyond max_relative_sigma x distance
  kRejected,             ///< StateHelper refused it (singular H_f, covariance not PD)
};

struct SlamUpdateResult {
  ObservationCounts observations;  ///< of the landmark observations
  bool updated = false;            ///< EkfUpdate applied
  int rows = 0;
};

class SlamUpdater {
 public:
  /// options: the MSCKF updater's (pixel sigma, gate, Jacobians, triangulation), shared.
  /// Throws InputError if they or the intrinsics are invalid.
  SlamUpdater(const MsckfOptions& options, const CameraIntrinsics& intrinsics);

  /// The EKF update with this frame's observations of landmarks in the state; the state is
  /// at the frame's IMU time t_cam + td_hat, w_I_rad_s the bias-corrected rate there.
  /// Observations of ids not in the state are ignored. Throws UpdateRejected (state
  /// unchanged) from StateHelper::EkfUpdate.
  SlamUpdateResult Update(State* state, const std::vector<SlamObservation>& observations,
                          const Eigen::Vector3d& w_I_rad_s) const;

  /// Rows of one observation: r (2) and H over `vars` ([imu, extrinsics if estimated, td if
  /// estimated, landmark]) with the configured Jacobians and the observability constraint.
  /// False if the landmark is not in front of the camera. Public for tests.
  bool Linearize(const State& state, const LandmarkVariable& landmark, const Eigen::Vector2d& uv_px,
                 const Eigen::Vector3d& w_I_rad_s, std::vector<Variable*>* vars,
                 Eigen::Matrix<double, 2, Eigen::Dynamic>* H, Eigen::Vector2d* r) const;

  /// Delayed initialisation of landmarks from tracks over the clone window (the track's
  /// feature id becomes the landmark's); the null-space rows of all initialised tracks are
  /// then one EkfUpdate. Returns the status of each track (in order) and counts into
  /// *counts. A track whose landmark would have a pixel-noise sigma (sigma_px |R1^-1|, its
  /// largest axis) above max_relative_sigma times its distance to the newest clone's camera is
  /// not initialised (kPoorlyConditioned); neither is one that does not linearise
  /// (kLinearizationFailed: too short, no parallax...). Neither is counted: the caller uses
  /// such a track otherwise (an MSCKF constraint, or tracked on).
  /// Throws UpdateRejected from that update (the landmarks stay, initialised).
  std::vector<LandmarkInitStatus> Initialize(State* state, const std::vector<MsckfTrack>& tracks,
                                             MsckfCounters* counts,
                                             double max_relative_sigma = 1.0) const;

  const MsckfOptions& options() const { return options_; }
  const CameraModel& camera() const { return camera_; }

 private:
  MsckfOptions options_;
  CameraModel camera_;
  double gate_2dof_;
};

}  // namespace tdvio

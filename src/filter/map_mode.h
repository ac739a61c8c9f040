// Map mode of the Estimator (Li & Mourikis 2014 sec. 4.3, 7.1): EKF updates with the
// observations of known landmarks (update/map_updater.h), and the static initialisation
// from a window of PnP poses of those landmarks (docs/math/error_state.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "filter/estimator_mode.h"
#include "propagation/imu_buffer.h"
#include "state/state.h"
#include "update/map_updater.h"

namespace tdvio {

class MapMode : public EstimatorMode {
 public:
  MapMode(const EstimatorOptions& options, const CameraIntrinsics& intrinsics);

  /// Throws InputError on a duplicate id or a non-finite position.
  void SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame) override;
  bool board() const override { return map_.frame() == LandmarkFrame::kBoard; }
  bool has_landmarks() const override { return has_landmarks_; }

  /// Static init from the PnP poses (with the initial extrinsics and td) of the frames
  /// over options.init.static_window_s ending at this frame (IMU time t_ns): pose of the
  /// last one, velocity from a fit of the positions, board gravity from the rotated
  /// accelerometer. False with the reason while collecting or on failure.
  bool StaticGuess(const CameraFrame& frame, int64_t t_ns, const ImuBuffer& imu,
                   const CameraImuCalibration& calib, InitGuess* guess, std::string* why,
                   const Eigen::Matrix3d* known_R_G_B) override;
  /// The initial pose came from the initialising frame's PnP: it is not used again.
  bool UpdatesInitialFrame() const override { return false; }
  /// Two frames at one IMU time are two updates of the same state.
  bool NeedsDistinctTimes() const override { return false; }

  /// Linearise the frame's observations at the propagated state (w_I: bias-corrected rate
  /// at its IMU time); while the state spreads the predictions by more than the pixel
  /// sigma (a wide gate), first drop those inconsistent with the frame's RANSAC-PnP pose
  /// (counted as pnp_outlier), linearise again and iterate (update/map_iterated_update.h);
  /// compress, EKF update. The first update waits for update.first_window_s of frames and
  /// uses them all. Throws FilterError (state unchanged).
  ModeUpdate Update(State* state, const CameraFrame& frame, const FrameContext& ctx) override;
  int updates_done() const override { return updates_done_; }
  /// The iterated update moves the observation time back by up to a few prior sigmas of td.
  int64_t imu_history_ns() const override { return imu_history_ns_; }
  /// ... and forward by up to 3 sigma of td (at most 0.5 s): the IMU data must reach there.
  int64_t imu_lookahead_ns(const State& state) const override;
  std::unique_ptr<EstimatorMode> Fresh() const override;

 private:
  struct InitPose {
    int64_t t_imu_ns = 0;  // t_cam + td of the initial guess
    Eigen::Matrix3d R_M_I = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_M_I = Eigen::Vector3d::Zero();
  };
  bool PnP(const CameraFrame& frame, Eigen::Matrix3d* R_M_C, Eigen::Vector3d* p_M_C,
           std::string* why) const;
  Eigen::Vector3d InitVelocityAt(int64_t t_ns) const;
  /// The frame without the observations that RANSAC-PnP finds inconsistent with the others.
  CameraFrame WithoutPnpOutliers(const CameraFrame& frame, int64_t* outliers) const;

  InitOptions init_;
  MapUpdaterOptions update_;
  MapUpdater map_;
  bool has_landmarks_ = false;
  int updates_done_ = 0;
  int64_t imu_history_ns_ = 0;
  std::vector<CameraFrame> first_window_;  ///< frames waiting for the first update
  std::vector<InitPose> init_poses_;  // static init: PnP poses of the window
};

}  // namespace tdvio

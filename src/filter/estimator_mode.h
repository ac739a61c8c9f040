// One filter mode of the Estimator, behind one interface: a frame in at its IMU time
// t_cam + td_hat, an update out. The Estimator (filter/estimator.cpp) owns what the modes
// share: the IMU buffer, propagation, the deferral of frames until the IMU covers them, the
// initial state and its covariance (filter/initial_state.h), the first-window re-run and
// the stop on a FilterError. A mode builds residuals and Jacobians and updates the state
// through StateHelper. Modes: map (known landmarks, Li & Mourikis 2014 sec. 4.3;
// filter/map_mode.h) and MSCKF (sec. 5.2; filter/msckf_mode.h); MakeEstimatorMode picks one.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/filter/frame_result.h"
#include "filter/static_init.h"
#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "state/state.h"

namespace tdvio {

/// What one mode's update with one frame returns to the Estimator.
struct ModeUpdate {
  FrameStatus status = FrameStatus::kNoUpdate;  ///< kUpdated, kNoUpdate or kHeld
  ObservationCounts observations;
  MsckfCounters msckf;  ///< MSCKF mode: tracks of this frame (zero in map mode)
  int linearisations = 0;  ///< linearisations of this frame's update (0: none)
  /// The update would have broken the covariance and was not applied (UpdateRejected).
  bool update_rejected = false;
  std::string message;     ///< what the mode did with the frame, when noteworthy
};

/// What a mode's update may use besides the state and the frame: the bias-corrected rate at
/// the frame's IMU time, and the IMU data with the propagator (to evaluate a measurement at
/// another time along the IMU data: the map mode's iterated update).
struct FrameContext {
  Eigen::Vector3d w_I_rad_s = Eigen::Vector3d::Zero();
  const ImuBuffer* imu = nullptr;
  const Propagator* propagator = nullptr;
};

class EstimatorMode {
 public:
  virtual ~EstimatorMode() = default;

  /// The initial guess of a static initialisation at the frame's IMU time t_ns (map: the
  /// PnP poses of a window of frames; MSCKF: the IMU at rest). known_R_G_B (board mode, a
  /// re-initialisation): the board tilt learned so far, used instead of estimating it again.
  /// False with the reason while collecting or on failure.
  virtual bool StaticGuess(const CameraFrame& frame, int64_t t_ns, const ImuBuffer& imu,
                           const CameraImuCalibration& calib, InitGuess* guess,
                           std::string* why, const Eigen::Matrix3d* known_R_G_B) = 0;
  /// Landmarks are known (the map mode): a re-initialisation can find the pose by PnP.
  virtual bool has_landmarks() const { return false; }
  /// The frame that initialised the filter is also the first update (the MSCKF's clone
  /// window starts with it; the map mode's initial pose came from that frame's PnP).
  virtual bool UpdatesInitialFrame() const = 0;
  /// Every frame needs a state time of its own (a clone per frame): a frame at the state's
  /// time is dropped, not updated again.
  virtual bool NeedsDistinctTimes() const = 0;
  /// Known landmarks (map mode); other modes throw InputError.
  virtual void SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame);
  /// Landmarks in a board frame whose tilt is estimated (the state gets R_G_B).
  virtual bool board() const { return false; }
  /// The first estimates of the IMU are kept for propagation (FEJ / OC Phi).
  virtual bool UsesFirstEstimates() const { return false; }
  /// Frames of the first window to record for its re-run at the first update's td
  /// (filter/first_window.h); 0: no re-run.
  virtual int FirstWindowFrames() const { return 0; }
  /// The full covariance test runs at every N-th update that asks for it.
  virtual int full_check_interval() const { return 1; }

  /// IMU data the mode needs before the state's time (the Estimator prunes older samples).
  virtual int64_t imu_history_ns() const { return 0; }
  /// IMU data the mode needs beyond a frame's IMU time t_cam + td_hat before it updates with
  /// it (the Estimator defers the frame until then; Estimator::Flush waives it).
  virtual int64_t imu_lookahead_ns(const State& /*state*/) const { return 0; }

  /// The update with one frame; the state is at the frame's IMU time. Throws FilterError
  /// (state unchanged by the failed update).
  virtual ModeUpdate Update(State* state, const CameraFrame& frame, const FrameContext& ctx) = 0;
  /// Updates applied so far.
  virtual int updates_done() const = 0;
  /// The first update has been tried (the MSCKF's deferred one: its window was full), with
  /// or without a usable measurement.
  virtual bool first_update_attempted() const { return updates_done() > 0; }
  /// A mode as this one was before any frame (same options, intrinsics and landmarks), for
  /// the first window's re-run.
  virtual std::unique_ptr<EstimatorMode> Fresh() const = 0;
};

/// The mode of options.mode. Throws InputError if its options or the intrinsics are
/// invalid, or if the mode is not implemented.
std::unique_ptr<EstimatorMode> MakeEstimatorMode(const EstimatorOptions& options,
                                                 const CameraIntrinsics& intrinsics);

}  // namespace tdvio

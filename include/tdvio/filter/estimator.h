// Estimator: the deterministic, single-threaded facade of the tdvio EKF with online
// camera-IMU time offset and extrinsic calibration (Li & Mourikis, IJRR 2014, sec. 4).
// Feed IMU samples and camera frames in (roughly) time order; every frame is processed
// once the IMU covers its IMU time t_cam + td_hat (sec. 4.4): propagate to that time,
// update with the frame's observations of known landmarks (map mode), report the result.
//
// Error convention (docs/math/error_state.md): x = x_hat [+] dx with
//   R_G_I = Exp(dtheta_G) R_hat_G_I  (error in G),   p, v, biases additive,
//   R_C_I = Exp(dphi_C)  R_hat_C_I  (error in C),    p_C_I additive,  td additive,
//   R_G_B = Exp([dx, dy, 0]) R_hat_G_B (board mode; yaw of the board is the gauge).
// Errors returned by ErrorAgainst() are truth [-] estimate in this convention, with the
// matching covariance blocks, so NEES uses one convention everywhere.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/update/msckf_updater.h"

namespace tdvio {

class State;

enum class FrameStatus {
  kUpdated,         ///< propagated and updated with >= 1 observation
  kInitialized,     ///< this frame initialised the filter (no update with it)
  kNoUpdate,        ///< propagated, but no observation survived (see rejected counts)
  kNotInitialized,  ///< could not initialise yet (e.g. too few observations for PnP)
  kDeferred,        ///< waiting for IMU up to t_cam + td_hat; result comes later
  kDropped,         ///< not processed: out of order, behind the state, pending overflow,
                    ///< or an IMU gap over its interval (see message)
  kStopped,         ///< the filter has stopped (see Estimator::stop_reason())
};
std::string FrameStatusName(FrameStatus s);

/// Observation counts, by outcome.
struct ObservationCounts {
  int64_t used = 0;
  int64_t unknown_landmark = 0;  ///< feature_id not in the map
  int64_t non_finite = 0;        ///< NaN / inf pixel
  int64_t behind_camera = 0;     ///< landmark not in front of the camera (depth < min)
  int64_t gated = 0;             ///< failed the chi-square (Mahalanobis) gate
  /// Map mode: inconsistent with the pose RANSAC-PnP fits to the frame's other
  /// observations (update/pnp_consistency.h), removed before the update.
  int64_t pnp_outlier = 0;
  /// MSCKF: observation of an ended track that was not used (too short, triangulation
  /// failed, behind a camera, gated: FrameResult::msckf says which, per track).
  int64_t unused_track = 0;
  int64_t rejected() const {
    return unknown_landmark + non_finite + behind_camera + gated + pnp_outlier + unused_track;
  }
  void Add(const ObservationCounts& o);
};

struct FrameResult {
  int64_t t_cam_ns = 0;        ///< frame stamp (camera clock)
  int64_t t_imu_ns = 0;        ///< IMU time it was processed at, t_cam + td_hat
  FrameStatus status = FrameStatus::kDropped;
  ObservationCounts observations;
  MsckfCounters msckf;         ///< MSCKF mode: the tracks that ended with this frame
  /// MSCKF mode: linearisations of this frame's update (1: plain EKF; more: iterated, or the
  /// linearity check of a large correction; 0: no update).
  int linearisations = 0;
  /// Wall time of the mode's work on this frame (map: linearise + update; MSCKF: clone,
  /// tracks, update, marginalisation), excluding propagation. 0 when not processed.
  double update_wall_ms = 0.0;
  /// The same work's CPU time on the calling thread (CLOCK_THREAD_CPUTIME_ID): what one core
  /// spends, insensitive to other processes' load. 0 when not processed.
  double update_cpu_ms = 0.0;
  std::string message;         ///< why, for kDropped / kNotInitialized / kStopped
};

struct EstimatorCounters {
  int64_t imu_accepted = 0;
  int64_t imu_rejected_out_of_order = 0;  ///< t_ns <= previous sample's
  int64_t imu_rejected_non_finite = 0;
  int64_t imu_gaps = 0;                   ///< accepted samples > max_imu_gap_s after the previous
  int64_t frames_received = 0;
  int64_t frames_used = 0;                ///< kUpdated
  int64_t frames_no_update = 0;
  int64_t frames_dropped = 0;
  int64_t frames_not_initialized = 0;
  ObservationCounts observations;
  MsckfCounters msckf;                    ///< MSCKF mode: track totals
};

/// Current estimate (state at IMU time t_ns) with 1-sigma of each error component.
struct EstimateSnapshot {
  int64_t t_ns = 0;  ///< IMU time of the state (= t_cam + td_hat of the last frame)
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_mps2 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_C_I = Eigen::Vector3d::Zero();
  double td_s = 0.0;
  bool has_board = false;                                   ///< board-frame map in use
  Eigen::Matrix3d R_G_B = Eigen::Matrix3d::Identity();
  // Sigmas in the error convention above (0 for a variable that is not estimated).
  Eigen::Vector3d sigma_theta_G_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_p_G_I_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_v_G_I_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_ba_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_phi_C_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d sigma_p_C_I_m = Eigen::Vector3d::Zero();
  double sigma_td_s = 0.0;
  Eigen::Vector2d sigma_board_rad = Eigen::Vector2d::Zero();
};

/// truth [-] estimate in the error convention, with the filter's covariance blocks.
/// Order of imu: [dtheta_G, dp_G_I, dv_G_I, dbg, dba]; extrinsics: [dphi_C, dp_C_I].
struct EstimationError {
  Eigen::Matrix<double, 15, 1> imu = Eigen::Matrix<double, 15, 1>::Zero();
  Eigen::Matrix<double, 15, 15> P_imu = Eigen::Matrix<double, 15, 15>::Zero();
  bool has_velocity = false;  ///< truth had a velocity (else imu.segment<3>(6) is 0)
  bool has_biases = false;    ///< truth had biases (else imu.tail<6>() is 0)
  Eigen::Matrix<double, 6, 1> extrinsics = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> P_extrinsics = Eigen::Matrix<double, 6, 6>::Zero();
  bool extrinsics_estimated = false;
  double td_s = 0.0;
  double P_td = 0.0;  ///< [s^2]
  bool td_estimated = false;
};

class Estimator {
 public:
  /// Throws InputError if the options, intrinsics or IMU noise are invalid (the message
  /// says which and why), or if the mode is not implemented (slam).
  /// Modes: kMap (filter/map_mode.h) and kMsckf (filter/msckf_mode.h; init static from the
  /// IMU at rest, filter/static_init.h, or ground truth).
  Estimator(const EstimatorOptions& options, const CameraImuCalibration& initial_calibration,
            const ImuNoise& imu_noise);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;
  Estimator(Estimator&&) noexcept;
  Estimator& operator=(Estimator&&) noexcept;

  /// Map mode: the known landmarks (feature_id of an observation = landmark id), in G
  /// (kWorld) or in a board frame B (kBoard: R_G_B is estimated, board origin = G origin).
  /// Throws InputError on a duplicate id or a non-finite position. Call before frames.
  void SetMapLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame);

  /// InitMode::kGroundTruth: the state at IMU time truth.t_ns (should be at or shortly
  /// before the first frame's IMU time); velocity/biases used when present, else 0.
  /// R_G_B is used in board mode. Priors from options().init.
  void SetGroundTruthInit(const GroundTruthSample& truth,
                          const Eigen::Matrix3d& R_G_B = Eigen::Matrix3d::Identity());

  /// Adds one IMU sample. Returns false (and counts why) for a non-finite sample or one
  /// not after the previous; it is then ignored. May process deferred frames.
  bool AddImu(const ImuSample& sample);

  /// Adds one frame: processes it now if the IMU covers t_cam + td_hat, else defers it
  /// (status kDeferred; its result is returned later by TakeDeferredResults()).
  FrameResult AddFrame(const CameraFrame& frame);

  /// Results of frames that were deferred and have since been processed, in order.
  std::vector<FrameResult> TakeDeferredResults();

  /// Frames still waiting for IMU data.
  int pending_frames() const;

  bool initialized() const;
  bool stopped() const;            ///< a FilterError stopped the filter
  std::string stop_reason() const;

  EstimateSnapshot estimate() const;  ///< meaningful once initialized()

  /// Error of the current estimate against truth at the state's time (interpolate the
  /// truth at estimate().t_ns) and the true calibration.
  EstimationError ErrorAgainst(const GroundTruthSample& truth,
                               const CameraImuCalibration& true_calibration) const;

  const EstimatorCounters& counters() const;
  const EstimatorOptions& options() const;
  const State& state() const;  ///< the filter state (for updaters and diagnostics)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tdvio

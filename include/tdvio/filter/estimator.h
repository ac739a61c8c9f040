// Estimator: the deterministic, single-threaded facade of the tdvio EKF with online
// camera-IMU time offset and extrinsic calibration (Li & Mourikis, IJRR 2014, sec. 4).
// Feed IMU samples and camera frames in (roughly) time order; every frame is processed
// once the IMU covers its IMU time t_cam + td_hat (sec. 4.4): propagate to that time,
// update with the frame (map mode: observations of known landmarks; MSCKF: feature tracks
// over a window of clones), report the result. For threads and queues around it see
// docs/DESIGN.md; for a worked example, examples/consumer/.
//
// Error convention (docs/math/error_state.md): x = x_hat [+] dx with
//   R_G_I = Exp(dtheta_G) R_hat_G_I  (error in G),   p, v, biases additive,
//   R_C_I = Exp(dphi_C)  R_hat_C_I  (error in C),    p_C_I additive,  td additive,
//   R_G_B = Exp([dx, dy, 0]) R_hat_G_B (board mode; yaw of the board is the gauge).
// EstimateSnapshot's covariance is in this convention, and so are the errors of
// tdvio/eval/estimation_error.h (truth [-] estimate), so NEES uses one convention everywhere.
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
#include "tdvio/filter/frame_result.h"
#include "tdvio/filter/health.h"
#include "tdvio/filter/identifiability.h"

namespace tdvio {

/// Current estimate (state at IMU time t_ns) with its covariance, in the error convention
/// above. P is over the error vector of kSnapshotDim components
///   [dtheta_G (3), dp_G_I (3), dv_G_I (3), dbg (3), dba (3), dphi_C (3), dp_C_I (3), dtd (1),
///    dboard (2)]
/// at the offsets below; the rows and columns of a variable that is not estimated (td or the
/// extrinsics held, no board) are zero. Another estimator can fuse it as a Gaussian.
struct EstimateSnapshot {
  static constexpr int kTheta = 0, kP = 3, kV = 6, kBg = 9, kBa = 12;  ///< IMU blocks
  static constexpr int kPhiC = 15, kPCI = 18;                          ///< extrinsic blocks
  static constexpr int kTd = 21, kBoard = 22;
  static constexpr int kSnapshotDim = 24;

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
  bool imu_estimated = false;          ///< false before the filter is initialised
  bool extrinsics_estimated = false;
  bool td_estimated = false;
  bool board_estimated = false;
  int clones = 0;                      ///< MSCKF: clones in the state
  /// The filter's whole covariance (clones included, not only P below) is finite.
  bool covariance_finite = true;
  Eigen::Matrix<double, kSnapshotDim, kSnapshotDim> P =
      Eigen::Matrix<double, kSnapshotDim, kSnapshotDim>::Zero();

  /// Blocks of P (n x n at offset i), and 1-sigma per component (0 when not estimated).
  template <int n>
  Eigen::Matrix<double, n, n> Cov(int i) const { return P.template block<n, n>(i, i); }
  template <int n>
  Eigen::Matrix<double, n, 1> Sigma(int i) const {
    return P.template block<n, n>(i, i).diagonal().cwiseSqrt();
  }
  Eigen::Vector3d sigma_theta_G_rad() const { return Sigma<3>(kTheta); }
  Eigen::Vector3d sigma_p_G_I_m() const { return Sigma<3>(kP); }
  Eigen::Vector3d sigma_v_G_I_mps() const { return Sigma<3>(kV); }
  Eigen::Vector3d sigma_bg_rad_s() const { return Sigma<3>(kBg); }
  Eigen::Vector3d sigma_ba_mps2() const { return Sigma<3>(kBa); }
  Eigen::Vector3d sigma_phi_C_rad() const { return Sigma<3>(kPhiC); }
  Eigen::Vector3d sigma_p_C_I_m() const { return Sigma<3>(kPCI); }
  double sigma_td_s() const { return Sigma<1>(kTd)(0); }
  Eigen::Vector2d sigma_board_rad() const { return Sigma<2>(kBoard); }
};

/// A SLAM landmark of the state (mode slam): its feature id, position in G and the marginal
/// covariance of that position.
struct LandmarkEstimate {
  int64_t feature_id = 0;
  Eigen::Vector3d p_G_f = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sigma_m() const { return P.diagonal().cwiseMax(0.0).cwiseSqrt(); }
};

class Estimator {
 public:
  /// Throws InputError if the options, intrinsics or IMU noise are invalid (the message
  /// says which and why).
  /// Modes: kMap (filter/map_mode.h), kMsckf (filter/msckf_mode.h; init static from the
  /// IMU at rest, filter/static_init.h, or ground truth) and kSlam (filter/slam_mode.h).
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

  /// The end of the input: processes the frames still waiting as far as the IMU data reach
  /// (a mode may wait for IMU data beyond a frame's IMU time while td is uncertain: the map
  /// mode's iterated update), drops the rest with the reason; their results then come from
  /// TakeDeferredResults(). Frames and IMU samples may follow (a new stretch of input).
  void Flush();

  /// Frames still waiting for IMU data.
  int pending_frames() const;

  bool initialized() const;
  bool stopped() const;            ///< a FilterError stopped the filter
  std::string stop_reason() const;
  /// The filter's own verdict (tdvio/filter/health.h): lost (diverged, locked out, or an IMU
  /// gap) with the reason, and the losses and recoveries so far.
  const FilterHealth& health() const;
  /// Whether the recent motion reveals td (tdvio/filter/identifiability.h, Li & Mourikis
  /// sec. 6): the verdict on the last identifiability.window_s of gyro data, judged at each
  /// frame, and the run's segments of constant verdict (empty until a window is full).
  const IdentifiabilityVerdict& identifiability() const;
  const std::vector<IdentifiabilitySegment>& identifiability_segments() const;

  EstimateSnapshot estimate() const;  ///< meaningful once initialized()
  /// The SLAM landmarks in the state now, by feature id (empty in the other modes).
  std::vector<LandmarkEstimate> landmarks() const;

  const EstimatorCounters& counters() const;
  const EstimatorOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tdvio

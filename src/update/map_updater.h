// Map-based update (Li & Mourikis sec. 4.3): observations of landmarks with known
// positions, in G or in a board frame B (p_G = R_G_B p_B, board origin = G origin).
// Builds residuals and Jacobians over an ordered list of estimated variables only; the
// EKF update itself is StateHelper::EkfUpdate. Derivation: docs/math/map_update.md.
//
//   p_C = R_C_I R_I_G (p_G - p_G_I) + p_C_I          (eq. 23, at IMU time t + td)
//   z   = h(p_C) (pinhole + distortion, CameraModel)  (eq. 21-22)
//   H_td = H_theta R_G_I w_I + H_p v_G_I              (eq. 26, G-frame orientation error)
// R = sigma_px^2 I (+ sigma_t^2 H_td H_td^T over the whole frame when timestamp jitter is
// configured: eq. 32, one jitter shared by all observations of the frame).
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/types.h"
#include "tdvio/update/update_counters.h"
#include "tdvio/update/update_options.h"
#include "camera/camera_model.h"
#include "state/state.h"

namespace tdvio {

/// Jacobians of one predicted observation z wrt the error state (convention of
/// docs/math/error_state.md).
struct MapPointJacobians {
  Eigen::Matrix<double, 2, 3> dz_dtheta_G;   ///< IMU orientation error (in G)
  Eigen::Matrix<double, 2, 3> dz_dp_G_I;
  Eigen::Matrix<double, 2, 3> dz_dphi_C;     ///< extrinsic rotation error (in C)
  Eigen::Matrix<double, 2, 3> dz_dp_C_I;
  Eigen::Matrix<double, 2, 1> dz_dtd;        ///< eq. 26
  Eigen::Matrix<double, 2, 2> dz_dboard;     ///< R_G_B error about G x, y (board only)
};

/// Pose/calibration needed to predict observations at IMU time t + td_hat.
struct MapPredictionInput {
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_I_rad_s = Eigen::Vector3d::Zero();  ///< bias-corrected rate at t + td_hat
  Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_C_I = Eigen::Vector3d::Zero();
  bool board = false;                                   ///< landmark given in B
  Eigen::Matrix3d R_G_B = Eigen::Matrix3d::Identity();
};

/// Predicts the pixel of landmark p_m (in G, or in B if in.board). False when the point is
/// not in front of the camera (depth <= min_depth_m). Optional Jacobians.
bool PredictMapObservation(const MapPredictionInput& in, const Eigen::Vector3d& p_m,
                           const CameraModel& camera, double min_depth_m, Eigen::Vector2d* z,
                           MapPointJacobians* J = nullptr, Eigen::Vector3d* p_C = nullptr);

/// Where a frame's observations are linearised: the IMU pose, velocity and rate at the
/// observation time with the iterate's extrinsics and board tilt (`in`), and the Jacobian
/// of that pose error [dtheta_G, dp_G_I] with respect to the IMU error at the state's time.
/// At the state itself that Jacobian is [I 0]; an iterated update that moves td by dtd
/// evaluates the pose at t_cam + td_0 + dtd along the IMU data (Propagator::ShiftValue) and
/// passes the pose rows of that shift's Phi (docs/math/map_update.md, "Iterated update").
struct MapLinearizationPoint {
  MapPredictionInput in;
  Eigen::Matrix<double, 6, 15> dpose_dimu = Eigen::Matrix<double, 6, 15>::Identity();
  bool shifted = false;  ///< dpose_dimu is not [I 0]
  /// Covariance of that pose error beyond dpose_dimu times the state's: the IMU noise between
  /// the observation time and the state's (the first window's earlier frames,
  /// update/window_pose_noise.h); in the gate's S_i. Zero at the state's own time.
  Eigen::Matrix<double, 6, 6> pose_noise_cov = Eigen::Matrix<double, 6, 6>::Zero();
};

/// A linearised frame: r ~= H dx + n over `vars` (H columns in that order).
struct MapLinearization {
  std::vector<Variable*> vars;
  Eigen::MatrixXd H;
  Eigen::VectorXd r;
  Eigen::MatrixXd R;
  /// d r / d (the pose error of the rows' frame beyond dpose_dimu) [dtheta_G, dp_G_I]: rows x 6
  /// for a shifted linearisation of one frame (MapLinearizationPoint::shifted; empty when not
  /// shifted), rows x 6F with a block per frame for a stack of F frames (StackFrames).
  Eigen::MatrixXd G;
  ObservationCounts counts;
  std::vector<int64_t> used_ids;  ///< landmark ids of the rows, 2 rows each
  /// Largest RMS spread of a prediction from the state's uncertainty alone,
  /// sqrt(trace(H_i P H_i^T) / 2) over the observations [px]: when it is not small against
  /// the pixel sigma, the gate is wide and passes gross outliers.
  double max_state_sigma_px = 0.0;
};

/// Appends b's rows to a (linearisations over the same variables): H and r stacked, counts
/// summed, ids concatenated; R block diagonal, or (identity_noise, for whitened rows) not
/// kept: a.R is left empty for the caller to set. G is not stacked (StackFrames,
/// update/map_iterated_update.h, puts each frame's in its own block).
void AppendRows(MapLinearization* a, MapLinearization&& b, bool identity_noise = false);

/// Rows multiplied by R^-1/2 (R = L L^T: H <- L^-1 H, r <- L^-1 r, G <- L^-1 G); R left
/// empty (identity).
void WhitenRows(MapLinearization* lin);

class MapUpdater {
 public:
  MapUpdater(const MapUpdaterOptions& options, const CameraIntrinsics& intrinsics);

  /// Throws InputError on a duplicate id or a non-finite position.
  void SetLandmarks(const std::vector<Landmark>& landmarks, LandmarkFrame frame);
  LandmarkFrame frame() const { return frame_; }
  size_t num_landmarks() const { return landmarks_.size(); }
  /// Nullptr if unknown.
  const Eigen::Vector3d* Landmark(int64_t id) const;

  /// Residuals and Jacobians of the frame's observations at the state's current time
  /// (which must be t_cam + td_hat), w_I_rad_s the bias-corrected rate there. Gated per
  /// observation with S_i = H_i P H_i^T + R_i.
  MapLinearization Linearize(State* state, const CameraFrame& frame,
                             const Eigen::Vector3d& w_I_rad_s) const;
  /// The same at a linearisation point of an iterated update (`at`; the variables and P
  /// are the state's); gate false: no chi-square gate (the iterations keep the
  /// observations the gate admitted at the prior).
  MapLinearization Linearize(State* state, const CameraFrame& frame,
                             const MapLinearizationPoint& at, bool gate = true) const;
  /// The variables a linearisation is over, in the order of its columns: the IMU, then the
  /// extrinsics, td and the board tilt when estimated.
  std::vector<Variable*> Variables(State* state) const;
  /// The linearisation point of the state itself (w_I_rad_s: the bias-corrected rate).
  MapLinearizationPoint PointAt(const State& state, const Eigen::Vector3d& w_I_rad_s) const;

  /// QR-compresses lin (update/measurement_compression.h) to as many rows as columns when
  /// R = sigma_px^2 I (no timestamp jitter) and there are more rows than columns; the EKF
  /// update is unchanged (gate before compressing: Linearize does). Returns true if done;
  /// used_ids no longer matches the rows then.
  bool Compress(MapLinearization* lin) const;

  const CameraModel& camera() const { return camera_; }
  const MapUpdaterOptions& options() const { return options_; }

 private:
  MapUpdaterOptions options_;
  CameraModel camera_;
  double gate_threshold_;  ///< chi2 quantile, 2 dof (infinity when disabled)
  LandmarkFrame frame_ = LandmarkFrame::kWorld;
  std::unordered_map<int64_t, Eigen::Vector3d> landmarks_;
};

}  // namespace tdvio

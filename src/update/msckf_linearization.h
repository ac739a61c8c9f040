// Linearisation of one MSCKF feature track (Li & Mourikis 2014 sec. 5.2; docs/math/msckf.md):
// the feature triangulated from the clones and the current extrinsics, the predicted pixels
// (eq. 23) with their Jacobians wrt the clone poses, the extrinsics and the feature, and the
// observability constraint of those Jacobians (OC-EKF). The building block of the MSCKF
// update (update/msckf_updater.h), shared by every mode that sees features from IMU poses.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tdvio/update/update_counters.h"
#include "tdvio/update/update_options.h"
#include "camera/camera_model.h"
#include "state/state.h"
#include "update/msckf_tracks.h"

namespace tdvio {

/// What became of one track.
enum class MsckfTrackStatus {
  kUsed = 0,
  kTooShort,             ///< fewer than min_track_length usable observations
  kTriangulationFailed,  ///< see MsckfCounters::triangulation for the reason
  kProjectionFailed,     ///< the triangulated point is not in front of some clone's camera
  kGated,                ///< failed the chi-square gate
};
const char* MsckfTrackStatusName(MsckfTrackStatus status);


/// Linearised system of one track before the null-space projection:
/// r ≈ H_x dx + H_f dp_f + n, rows 2 per observation (in clone_keys order).
/// Columns of H_x: [dθ_G, dp_G_I] of clone clone_keys[k] at 6k, then (if with_extrinsics)
/// [dφ_C, dp_C_I] at 6 * clone_keys.size().
struct MsckfFeatureSystem {
  int64_t feature_id = 0;
  std::vector<int64_t> clone_keys;
  bool with_extrinsics = false;
  Eigen::Vector3d p_G_f = Eigen::Vector3d::Zero();
  Eigen::MatrixXd H_x;
  Eigen::MatrixXd H_f;
  Eigen::VectorXd r;
  /// H_f^T H_f before the observability constraint (H_f_gram / sigma_px^2: the feature's
  /// information from the pixel noise; update/feature_linearity.h).
  Eigen::Matrix3d H_f_gram = Eigen::Matrix3d::Zero();
};

/// Observability constraint (docs/math/msckf.md, "Observability-constrained Jacobians";
/// Hesch et al. 2014, per track): [H_x | H_f] of one track (MsckfFeatureSystem layout:
/// clone columns at 6k, extrinsics if with_extrinsics, then the feature) is replaced in
/// place by H* = H - H N (N^T N)^-1 N^T, the minimal (Frobenius) change with H* N = 0, N the
/// 4 gauge directions: translation ([0; I] per clone, I for the feature) and yaw about G's
/// z ([e_z; e_z x p_fej[k]] per clone, e_z x p_G_f for the feature); extrinsic rows of N
/// are 0, so those columns are unchanged. Throws InputError on a size mismatch.
void ApplyObservabilityConstraint(const std::vector<Eigen::Vector3d>& p_G_I_fej,
                                  bool with_extrinsics, const Eigen::Vector3d& p_G_f,
                                  Eigen::MatrixXd* H_x, Eigen::MatrixXd* H_f);

/// Predicted raw pixel of p_G_f seen from the camera of IMU pose (R_G_I, p_G_I) with
/// extrinsics (R_C_I, p_C_I): p_C = R_C_I R_G_I^T (p_G_f - p_G_I) + p_C_I (eq. 23).
/// Optional Jacobians in the error convention of docs/math/msckf.md (eq. 26 for IMU-pose
/// clones): wrt [dθ_G, dp_G_I] of the pose, [dφ_C, dp_C_I] of the extrinsics, dp_G_f.
/// False (outputs undefined) if the point is not at least min_depth_m in front.
bool PredictPixel(const CameraModel& camera, const Eigen::Matrix3d& R_G_I,
                  const Eigen::Vector3d& p_G_I, const Eigen::Matrix3d& R_C_I,
                  const Eigen::Vector3d& p_C_I, const Eigen::Vector3d& p_G_f,
                  Eigen::Vector2d* uv_px, Eigen::Matrix<double, 2, 6>* duv_dpose = nullptr,
                  Eigen::Matrix<double, 2, 6>* duv_dextrinsics = nullptr,
                  Eigen::Matrix<double, 2, 3>* duv_dpf = nullptr, double min_depth_m = 1e-3);

/// Camera pose of the clone keyed t_cam_ns at the current extrinsics: R_C_G and p_G_C
/// (T_G_C = T_G_I T_I_C). False if there is no such clone.
bool CameraOfClone(const State& state, int64_t t_cam_ns, Eigen::Matrix3d* R_C_G,
                   Eigen::Vector3d* p_G_C);

/// Triangulates one track from the state's clones and extrinsics and linearises its
/// observations (no null-space projection, no gate): the clone blocks at the clones' first
/// estimates (jacobians kFej) or current values (kCurrent, kOc; with kOc the returned
/// [H_x | H_f] is the observability-constrained one). Observations without a clone, repeated
/// in a frame or not undistortable are dropped and counted in *counts (if given); the
/// triangulation's failure reason goes to *triangulation_status (if given).
MsckfTrackStatus LinearizeTrack(const State& state, const MsckfTrack& track,
                                const CameraModel& camera, const MsckfOptions& options,
                                MsckfJacobians jacobians, MsckfFeatureSystem* system,
                                TriangulationStatus* triangulation_status = nullptr,
                                MsckfCounters* counts = nullptr);

}  // namespace tdvio

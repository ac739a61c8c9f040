// The board source curve of TD-ICP (Kelly & Sukhatme 2010, sec. 4.2.2): per frame the camera
// orientation R_B_C in the board frame from the corners: a PnP start (IPPE, planar board),
// a Ceres refinement of the pose over the corners with the camera model (eq. 12 with the
// distortion of camera/camera_model.h), and the orientation covariance from
// ceres::Covariance. Derivation: docs/math/tdicp.md ("Board source curve").
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/orientation_curve.h"
#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/types.h"
#include "camera/camera_model.h"

namespace tdvio {

using BoardCurveOptions = TdIcpBoardOptions;

/// The residual of one corner: uv - pi(Exp(phi) R0 p_B + p_C_B) in pixels, with x = [phi;
/// p_C_B] (left perturbation of R_C_B = Exp(phi) R0) and its Jacobian d_r_d_x (2 x 6).
/// False when the point is behind the camera.
bool BoardCornerResidual(const CameraModel& camera, const Eigen::Matrix3d& R0_C_B,
                         const Eigen::Vector3d& p_B, const Eigen::Vector2d& uv_px,
                         const Eigen::Matrix<double, 6, 1>& x, Eigen::Vector2d* r_px,
                         Eigen::Matrix<double, 2, 6>* d_r_d_x = nullptr);

struct BoardPose {
  bool ok = false;
  Eigen::Quaterniond q_C_B = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_C_B = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rot_cov_rad2 = Eigen::Matrix3d::Zero();  ///< of R_B_C's right perturbation
  double rms_px = 0;
  int corners = 0;
};

/// The pose of one frame from its observations of the board landmarks (matched by id).
BoardPose EstimateBoardPose(const CameraModel& camera, const std::vector<FeatureObservation>& obs,
                            const std::vector<Landmark>& landmarks, const BoardCurveOptions& options);

struct BoardCurve {
  OrientationCurve curve;   ///< rho of R_B_C per usable frame, stamped t_cam
  /// Per curve point: the index of its frame in the frames given, and the board's position
  /// in that camera (the PnP fit's p_C_B; the corner refinement starts there).
  std::vector<size_t> frame_index;
  std::vector<Eigen::Vector3d> p_C_B_m;
  int frames_used = 0, frames_skipped = 0;
};

/// The source curve of the frames (those with too few corners or a bad fit skipped).
BoardCurve BuildBoardCurve(const CameraModel& camera, const std::vector<CameraFrame>& frames,
                           const std::vector<Landmark>& landmarks,
                           const BoardCurveOptions& options);

}  // namespace tdvio

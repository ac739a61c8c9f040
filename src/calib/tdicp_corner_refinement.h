// TD-ICP's board answer refined over the corners (docs/math/tdicp.md, "Corner refinement"):
// a rotation-only maximum-likelihood fit in which the IMU's orientation at each frame is a
// variable, tied to the next frame's by the gyro (white rate noise of the gyro's density
// over the interval, from t_k + td to t_k+1 + td with the bias), the camera's orientation
// R_C_B(k) = R_C_I R_I0_I(k)^T R_I0_B and its position free per frame, and td, R_C_I and
// (unless it came from a rest period) the gyro bias fitted to every corner's pixel with the
// camera model. It sees what TD-ICP sees (no accelerometer, no positions over time) but lets
// the orientation wander by the gyro's noise between frames instead of taking the
// integrated curve as rigid (docs/RESULTS.md §10: on the real board a rigid curve puts td
// up to 0.5 ms from where the gyro's own noise model does).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/types.h"
#include "calib/orientation_curve_board.h"
#include "calib/orientation_curve_imu.h"
#include "camera/camera_model.h"

namespace tdvio {

/// Where the refinement starts: TD-ICP's answer (tdvio/calib/tdicp.h: q_S_D, q_D0_W, td)
/// and the bias its target curve was integrated with.
struct CornerRefinementStart {
  Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond q_I0_B = Eigen::Quaterniond::Identity();  ///< I0: the first IMU sample
  double td_s = 0;
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  bool estimate_bias = true;
};

struct CornerRefinement {
  /// ok, message, td_s, td_sigma_s (from the fit's information: pixel sigma, gyro density),
  /// the counts, rms_px and wall_s; CalibrateTdIcp adds the rest (ran, TD-ICP's td, the
  /// rotation's change and sigmas).
  TdIcpCornerRefinement report;
  Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d rot_cov_C_I_rad2 = Eigen::Matrix3d::Zero();  ///< left perturbation of R_C_I
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
};

/// One corner's residual (pixels): p_C = Exp(phi) R0_C_B (p_B - p_B_C) with
/// phi = phi_C - R_C_I eps (phi_C: R_C_I <- Exp(phi_C) R_C_I; eps: the frame's IMU
/// orientation R_I0_I <- R_I0_I Exp(eps)), r = uv - pi(p_C). Jacobians optional.
bool CornerRefinementResidual(const CameraModel& camera, const Eigen::Matrix3d& R0_C_B,
                              const Eigen::Matrix3d& R_C_I, const Eigen::Vector3d& p_B,
                              const Eigen::Vector2d& uv_px, const Eigen::Vector3d& phi_C,
                              const Eigen::Vector3d& eps, const Eigen::Vector3d& p_B_C,
                              Eigen::Vector2d* r_px, Eigen::Matrix<double, 2, 3>* d_r_d_phi = nullptr,
                              Eigen::Matrix<double, 2, 3>* d_r_d_eps = nullptr,
                              Eigen::Matrix<double, 2, 3>* d_r_d_p = nullptr);

/// The fit over the frames of `board` (the source curve's frames, with their PnP positions)
/// against imu (the samples TD-ICP integrated; the first is I0). ok = false with the
/// reason when it does not converge or too few frames fall within the IMU's span.
CornerRefinement RefineOverCorners(const CameraModel& camera,
                                   const std::vector<CameraFrame>& frames,
                                   const std::vector<Landmark>& landmarks, const BoardCurve& board,
                                   const std::vector<ImuSample>& imu,
                                   const ImuCurveOptions& imu_options,
                                   const CornerRefinementStart& start,
                                   const TdIcpBoardOptions& options);

}  // namespace tdvio

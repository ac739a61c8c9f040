// Measurement model of a SLAM landmark in the state (Li & Mourikis 2014 sec. 5.1): the pixel
// of landmark p_G_f in the image stamped t, taken at IMU time t + td, predicted from the IMU
// state at t + td_hat (eq. 23-24), with the Jacobians of H^SLAM (sec. 5.1): the IMU pose
// (eq. 26, H_theta and H_p), the extrinsics (H_phi, H_pc), td (eq. 26: H_td = H_theta
// R_G_I w_I + H_p v_G_I in our left-perturbation convention) and the landmark (H_f).
// Error conventions: docs/math/error_state.md; derivation: docs/math/slam.md.
#pragma once

#include <Eigen/Core>

#include "camera/camera_model.h"
#include "state/imu_state.h"

namespace tdvio {

/// Jacobians of one predicted raw pixel, each optional (named by the chain rule).
struct SlamObservationJacobians {
  Eigen::Matrix<double, 2, 6> d_uv_d_imu_pose;    ///< [dθ_G, dp_G_I] of the IMU state
  Eigen::Matrix<double, 2, 6> d_uv_d_extrinsics;  ///< [dφ_C, dp_C_I]
  Eigen::Matrix<double, 2, 1> d_uv_d_td;          ///< td (eq. 26)
  Eigen::Matrix<double, 2, 3> d_uv_d_p_G_f;       ///< the landmark
};

/// The raw pixel of p_G_f seen from the IMU state `imu` (at IMU time t + td_hat, the state's
/// time) with extrinsics (R_C_I, p_C_I); w_I_rad_s is the bias-corrected rate there (for the
/// td column). The pose Jacobians are evaluated at `imu_lin` (the IMU's first estimate, or
/// `imu` itself) and the landmark at p_G_f_lin. False (outputs undefined) if the point is
/// not at least min_depth_m in front of the camera (at the estimate or at the linearisation
/// point). Reuses PredictPixel (update/msckf_linearization.h), the clone model.
bool PredictLandmarkPixel(const CameraModel& camera, const ImuStateValue& imu,
                          const ImuStateValue& imu_lin, const Eigen::Vector3d& w_I_rad_s,
                          const Eigen::Matrix3d& R_C_I, const Eigen::Vector3d& p_C_I,
                          const Eigen::Vector3d& p_G_f, const Eigen::Vector3d& p_G_f_lin,
                          Eigen::Vector2d* uv_px, SlamObservationJacobians* jacobians = nullptr,
                          double min_depth_m = 1e-3);

}  // namespace tdvio

// The residuals of the batch calibration, with analytic Jacobians as optional outputs
// (tests/calib/batch_residuals_test.cpp checks each against central differences).
// Derivation: docs/math/batch_calibration.md.
//
// Variables and their tangents (all rotations perturbed on the right, R <- R Exp(d)):
//   node pose      (q_B_I, p_B_I)        tangent [dtheta_I (3), dp_B (3)]
//   node "speed"   (v_B_I, bg, ba)       tangent [dv (3), dbg (3), dba (3)]
//   extrinsics     (q_C_I, p_C_I)        tangent [dphi_I (3), dp_C (3)]  (T_C_I, Kalibr's T_cam_imu)
//   time offset    td_s                  (t_imu = t_cam + td_s)
//   gravity        g_B                   (3-vector here; the solver's 2-dof tangent is chained
//                                         on in batch_ceres_terms.cpp)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "calib/batch_preintegration.h"
#include "camera/camera_model.h"

namespace tdvio {
namespace calib {

/// The IMU state of one node of the batch problem, at the node's IMU time.
struct NodeState {
  Eigen::Quaterniond q_B_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_B_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_B_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_mps2 = Eigen::Vector3d::Zero();
};

/// What one board corner observation needs besides the variables: the node sits at IMU time
/// t_cam + td_lin_s, the image was taken at t_cam + td_s, i.e. dt = td_s - td_lin_s after
/// the node; w_m_rad_s is the gyro reading interpolated at the node time.
struct CornerMeasurement {
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();   ///< the corner in the board frame
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();  ///< its detection (raw pixels)
  Eigen::Vector3d w_m_rad_s = Eigen::Vector3d::Zero();
  double td_lin_s = 0;
};

/// Reprojection error r = pi(p_C) - uv [px] of a corner, with the IMU pose moved from the
/// node to the capture time to first order in dt (R = R_k Exp((w_m - bg) dt),
/// p = p_k + v_k dt), p_C = R_C_I R^T (p_B - p) + p_C_I. Returns false (outputs untouched)
/// when the corner is not in front of the camera.
bool ReprojectionResidual(const CameraModel& camera, const CornerMeasurement& m,
                          const NodeState& x, const Eigen::Quaterniond& q_C_I,
                          const Eigen::Vector3d& p_C_I, double td_s, Eigen::Vector2d* r_px,
                          Eigen::Matrix<double, 2, 6>* d_r_d_pose = nullptr,
                          Eigen::Matrix<double, 2, 9>* d_r_d_speed = nullptr,
                          Eigen::Matrix<double, 2, 6>* d_r_d_extrinsics = nullptr,
                          Eigen::Vector2d* d_r_d_td = nullptr);

/// Preintegrated-IMU residual between nodes i and j (Forster et al. 2017, eq. 45), order
/// [r_R (3), r_v (3), r_p (3)], not whitened:
///   r_R = Log((dR Exp(dR_dx dx))^T R_i^T R_j)
///   r_v = R_i^T (v_j - v_i - g dt) - (dv + dv_dx dx)
///   r_p = R_i^T (p_j - p_i - v_i dt - g dt^2 / 2) - (dp + dp_dx dx)
/// with dx = [bg_i - bg_lin, ba_i - ba_lin, intrinsics - intrinsics_lin]. The speed
/// Jacobian of j is zero in its bias columns (the biases of j enter only the random-walk
/// factor).
Eigen::Matrix<double, 9, 1> ImuResidual(
    const Preintegrated& pre, const NodeState& xi, const NodeState& xj, const Eigen::Vector3d& g_B,
    const ImuIntrinsicsVector& intrinsics, Eigen::Matrix<double, 9, 6>* d_r_d_pose_i = nullptr,
    Eigen::Matrix<double, 9, 9>* d_r_d_speed_i = nullptr,
    Eigen::Matrix<double, 9, 6>* d_r_d_pose_j = nullptr,
    Eigen::Matrix<double, 9, 9>* d_r_d_speed_j = nullptr,
    Eigen::Matrix<double, 9, 3>* d_r_d_g = nullptr,
    Eigen::Matrix<double, 9, kImuIntrinsicsDim>* d_r_d_intrinsics = nullptr);

}  // namespace calib
}  // namespace tdvio

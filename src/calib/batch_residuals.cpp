#include "calib/batch_residuals.h"

#include "math/so3.h"

namespace tdvio {
namespace calib {

using Eigen::Matrix3d;
using Eigen::Vector3d;

bool ReprojectionResidual(const CameraModel& camera, const CornerMeasurement& m,
                          const NodeState& x, const Eigen::Quaterniond& q_C_I,
                          const Vector3d& p_C_I, double td_s, Eigen::Vector2d* r_px,
                          Eigen::Matrix<double, 2, 6>* d_r_d_pose,
                          Eigen::Matrix<double, 2, 9>* d_r_d_speed,
                          Eigen::Matrix<double, 2, 6>* d_r_d_extrinsics,
                          Eigen::Vector2d* d_r_d_td) {
  // The IMU pose at the capture time, first order in dt (docs/math/batch_calibration.md,
  // "Board observations at t_cam + td").
  const double dt = td_s - m.td_lin_s;
  const Vector3d w = m.w_m_rad_s - x.bg_rad_s;
  const Vector3d phi = -w * dt;                 // Exp(phi) = Exp(w dt)^T
  const Matrix3d Exp_phi = so3::Exp(phi);
  const Matrix3d R_B_Ik = x.q_B_I.toRotationMatrix();
  const Matrix3d R_I_Bt = Exp_phi * R_B_Ik.transpose();  // R_t^T
  const Vector3d p_B_It = x.p_B_I + x.v_B_I * dt;
  const Vector3d u = R_B_Ik.transpose() * (m.p_B - p_B_It);
  const Vector3d p_I = Exp_phi * u;
  const Matrix3d R_C_I = q_C_I.toRotationMatrix();
  const Vector3d p_C = R_C_I * p_I + p_C_I;

  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> d_uv_d_pC;
  if (!camera.Project(p_C, &uv, &d_uv_d_pC)) return false;
  *r_px = uv - m.uv_px;

  const Eigen::Matrix<double, 2, 3> d_r_d_pI = d_uv_d_pC * R_C_I;
  if (d_r_d_pose != nullptr) {
    d_r_d_pose->leftCols<3>() = d_r_d_pI * Exp_phi * so3::Skew(u);
    d_r_d_pose->rightCols<3>() = -d_r_d_pI * R_I_Bt;
  }
  if (d_r_d_speed != nullptr) {
    d_r_d_speed->setZero();
    d_r_d_speed->leftCols<3>() = -d_r_d_pI * R_I_Bt * dt;
    d_r_d_speed->middleCols<3>(3) =
        -d_r_d_pI * Exp_phi * so3::Skew(u) * so3::RightJacobian(phi) * dt;
  }
  if (d_r_d_extrinsics != nullptr) {
    d_r_d_extrinsics->leftCols<3>() = -d_uv_d_pC * R_C_I * so3::Skew(p_I);
    d_r_d_extrinsics->rightCols<3>() = d_uv_d_pC;
  }
  if (d_r_d_td != nullptr) {
    *d_r_d_td = d_r_d_pI * (-w.cross(p_I) - R_I_Bt * x.v_B_I);
  }
  return true;
}

Eigen::Matrix<double, 9, 1> ImuResidual(
    const Preintegrated& pre, const NodeState& xi, const NodeState& xj, const Vector3d& g_B,
    const ImuIntrinsicsVector& intrinsics, Eigen::Matrix<double, 9, 6>* d_r_d_pose_i,
    Eigen::Matrix<double, 9, 9>* d_r_d_speed_i, Eigen::Matrix<double, 9, 6>* d_r_d_pose_j,
    Eigen::Matrix<double, 9, 9>* d_r_d_speed_j, Eigen::Matrix<double, 9, 3>* d_r_d_g,
    Eigen::Matrix<double, 9, kImuIntrinsicsDim>* d_r_d_intrinsics) {
  const double dt = pre.dt_s;
  Eigen::Matrix<double, kPreintCols, 1> dx;
  dx << xi.bg_rad_s - pre.bg_lin, xi.ba_mps2 - pre.ba_lin, intrinsics - pre.intrinsics_lin;
  const Matrix3d Ri = xi.q_B_I.toRotationMatrix();
  const Matrix3d Rj = xj.q_B_I.toRotationMatrix();
  const Vector3d corr = pre.dR_dx * dx;
  const Matrix3d dR_corr = pre.dR * so3::Exp(corr);
  const Matrix3d E = dR_corr.transpose() * Ri.transpose() * Rj;
  const Vector3d wv = xj.v_B_I - xi.v_B_I - g_B * dt;
  const Vector3d wp = xj.p_B_I - xi.p_B_I - xi.v_B_I * dt - 0.5 * g_B * dt * dt;

  Eigen::Matrix<double, 9, 1> r;
  r.segment<3>(0) = so3::Log(E);
  r.segment<3>(3) = Ri.transpose() * wv - (pre.dv + pre.dv_dx * dx);
  r.segment<3>(6) = Ri.transpose() * wp - (pre.dp + pre.dp_dx * dx);

  const Matrix3d Jr_inv = so3::RightJacobianInverse(r.segment<3>(0));
  // d r / d x for x = [bg, ba, intrinsics] of node i.
  Eigen::Matrix<double, 9, kPreintCols> d_r_d_x;
  d_r_d_x.topRows<3>() = -Jr_inv * E.transpose() * so3::RightJacobian(corr) * pre.dR_dx;
  d_r_d_x.middleRows<3>(3) = -pre.dv_dx;
  d_r_d_x.bottomRows<3>() = -pre.dp_dx;
  if (d_r_d_pose_i != nullptr) {
    d_r_d_pose_i->setZero();
    d_r_d_pose_i->block<3, 3>(0, 0) = -Jr_inv * Rj.transpose() * Ri;
    d_r_d_pose_i->block<3, 3>(3, 0) = so3::Skew(Ri.transpose() * wv);
    d_r_d_pose_i->block<3, 3>(6, 0) = so3::Skew(Ri.transpose() * wp);
    d_r_d_pose_i->block<3, 3>(6, 3) = -Ri.transpose();
  }
  if (d_r_d_speed_i != nullptr) {
    d_r_d_speed_i->setZero();
    d_r_d_speed_i->rightCols<6>() = d_r_d_x.leftCols<6>();
    d_r_d_speed_i->block<3, 3>(3, 0) = -Ri.transpose();
    d_r_d_speed_i->block<3, 3>(6, 0) = -Ri.transpose() * dt;
  }
  if (d_r_d_pose_j != nullptr) {
    d_r_d_pose_j->setZero();
    d_r_d_pose_j->block<3, 3>(0, 0) = Jr_inv;
    d_r_d_pose_j->block<3, 3>(6, 3) = Ri.transpose();
  }
  if (d_r_d_speed_j != nullptr) {
    d_r_d_speed_j->setZero();
    d_r_d_speed_j->block<3, 3>(3, 0) = Ri.transpose();
  }
  if (d_r_d_g != nullptr) {
    d_r_d_g->setZero();
    d_r_d_g->block<3, 3>(3, 0) = -Ri.transpose() * dt;
    d_r_d_g->block<3, 3>(6, 0) = -0.5 * Ri.transpose() * dt * dt;
  }
  if (d_r_d_intrinsics != nullptr) *d_r_d_intrinsics = d_r_d_x.rightCols<kImuIntrinsicsDim>();
  return r;
}

}  // namespace calib
}  // namespace tdvio

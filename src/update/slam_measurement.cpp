#include "update/slam_measurement.h"

#include "state/state_helper.h"
#include "update/msckf_linearization.h"

namespace tdvio {

bool PredictLandmarkPixel(const CameraModel& camera, const ImuStateValue& imu,
                          const ImuStateValue& imu_lin, const Eigen::Vector3d& w_I_rad_s,
                          const Eigen::Matrix3d& R_C_I, const Eigen::Vector3d& p_C_I,
                          const Eigen::Vector3d& p_G_f, const Eigen::Vector3d& p_G_f_lin,
                          Eigen::Vector2d* uv_px, SlamObservationJacobians* jacobians,
                          double min_depth_m) {
  // eq. 23-24 at the estimate.
  if (!PredictPixel(camera, imu.q_G_I.toRotationMatrix(), imu.p_G_I, R_C_I, p_C_I, p_G_f, uv_px,
                    nullptr, nullptr, nullptr, min_depth_m)) {
    return false;
  }
  if (jacobians == nullptr) return true;
  // eq. 26 at the linearisation point: the pose, extrinsic and landmark blocks as for a clone
  // (the IMU pose is the camera's pose at t + td_hat), then H_td through d pose / d td.
  Eigen::Vector2d uv_lin;
  SlamObservationJacobians& J = *jacobians;
  if (!PredictPixel(camera, imu_lin.q_G_I.toRotationMatrix(), imu_lin.p_G_I, R_C_I, p_C_I,
                    p_G_f_lin, &uv_lin, &J.d_uv_d_imu_pose, &J.d_uv_d_extrinsics,
                    &J.d_uv_d_p_G_f, min_depth_m)) {
    return false;
  }
  // The pose at t + td: R_G_I Exp(w dtd) = Exp(R_G_I w dtd) R_G_I, p_G_I + v_G_I dtd.
  J.d_uv_d_td = J.d_uv_d_imu_pose * StateHelper::CloneTdJacobian(imu_lin, w_I_rad_s);
  return true;
}

}  // namespace tdvio

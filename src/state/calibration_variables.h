// Calibration variables: camera-IMU extrinsics [q_C_I, p_C_I] (error [dphi_C, dp_C_I],
// R_C_I = Exp(dphi_C) R_hat_C_I), the time offset td (additive; t_imu = t_cam + td) and the
// board's gravity direction R_G_B (2-dof error about G's x and y axes,
// R_G_B = Exp([dx, dy, 0]) R_hat_G_B; the board's yaw is the unobservable gauge).
// See docs/math/error_state.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "state/variable.h"

namespace tdvio {

class Extrinsics : public Variable {
 public:
  static constexpr int kPhi = 0, kP = 3, kSize = 6;
  Extrinsics(const Eigen::Quaterniond& q_C_I, const Eigen::Vector3d& p_C_I)
      : Variable(kSize, "extrinsics"), q_(q_C_I.normalized()), p_(p_C_I), q_fej_(q_), p_fej_(p_) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override;
  void SaveFirstEstimate() override { q_fej_ = q_; p_fej_ = p_; }
  const Eigen::Quaterniond& q_C_I() const { return q_; }
  const Eigen::Vector3d& p_C_I() const { return p_; }  ///< origin of I in C
  Eigen::Matrix3d R_C_I() const { return q_.toRotationMatrix(); }
  void set(const Eigen::Quaterniond& q_C_I, const Eigen::Vector3d& p_C_I) {
    q_ = q_C_I.normalized();
    p_ = p_C_I;
  }

 private:
  Eigen::Quaterniond q_;
  Eigen::Vector3d p_;
  Eigen::Quaterniond q_fej_;
  Eigen::Vector3d p_fej_;
};

class TimeOffset : public Variable {
 public:
  explicit TimeOffset(double td_s) : Variable(1, "td"), td_s_(td_s), fej_(td_s) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override { td_s_ += dx(0); }
  void SaveFirstEstimate() override { fej_ = td_s_; }
  double td_s() const { return td_s_; }  ///< t_imu = t_cam + td_s
  void set(double td_s) { td_s_ = td_s; }

 private:
  double td_s_, fej_;
};

class BoardGravity : public Variable {
 public:
  explicit BoardGravity(const Eigen::Matrix3d& R_G_B)
      : Variable(2, "board_gravity"), R_(R_G_B), fej_(R_G_B) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override;
  void SaveFirstEstimate() override { fej_ = R_; }
  const Eigen::Matrix3d& R_G_B() const { return R_; }
  void set(const Eigen::Matrix3d& R_G_B) { R_ = R_G_B; }

 private:
  Eigen::Matrix3d R_, fej_;
};

}  // namespace tdvio

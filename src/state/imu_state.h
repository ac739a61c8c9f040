// IMU state [q_G_I, p_G_I, v_G_I, bg, ba] (Li & Mourikis eq. 2) with the 15-dim error
// [dtheta_G, dp, dv, dbg, dba] (eq. 3, but with the orientation error expressed in G as a
// left perturbation of the Hamilton q_G_I: R_G_I = Exp(dtheta_G) R_hat_G_I; see
// docs/math/error_state.md for the relation to the paper's JPL error).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "state/variable.h"

namespace tdvio {

/// Plain value of the IMU state (no covariance bookkeeping).
struct ImuStateValue {
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_mps2 = Eigen::Vector3d::Zero();

  /// x [+] dx in the convention above (dx of size 15).
  ImuStateValue BoxPlus(const Eigen::Matrix<double, 15, 1>& dx) const;
  /// The error dx such that b = a [+] dx, i.e. b [-] a.
  static Eigen::Matrix<double, 15, 1> BoxMinus(const ImuStateValue& b, const ImuStateValue& a);
};

class ImuState : public Variable {
 public:
  // Offsets of the error blocks.
  static constexpr int kTheta = 0, kP = 3, kV = 6, kBg = 9, kBa = 12, kSize = 15;

  explicit ImuState(const ImuStateValue& value = ImuStateValue())
      : Variable(kSize, "imu"), value_(value), fej_(value) {}
  void BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) override;
  void SaveFirstEstimate() override { fej_ = value_; }

  const ImuStateValue& value() const { return value_; }
  const ImuStateValue& fej() const { return fej_; }
  void set_value(const ImuStateValue& v) {
    value_ = v;
    value_.q_G_I.normalize();
  }

 private:
  ImuStateValue value_, fej_;
};

}  // namespace tdvio

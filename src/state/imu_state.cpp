#include "state/imu_state.h"

#include "math/so3.h"

namespace tdvio {

ImuStateValue ImuStateValue::BoxPlus(const Eigen::Matrix<double, 15, 1>& dx) const {
  ImuStateValue out;
  out.q_G_I = LeftPerturb(q_G_I, dx.segment<3>(ImuState::kTheta));
  out.p_G_I = p_G_I + dx.segment<3>(ImuState::kP);
  out.v_G_I = v_G_I + dx.segment<3>(ImuState::kV);
  out.bg_rad_s = bg_rad_s + dx.segment<3>(ImuState::kBg);
  out.ba_mps2 = ba_mps2 + dx.segment<3>(ImuState::kBa);
  return out;
}

Eigen::Matrix<double, 15, 1> ImuStateValue::BoxMinus(const ImuStateValue& b,
                                                     const ImuStateValue& a) {
  Eigen::Matrix<double, 15, 1> dx;
  // R_b = Exp(dtheta) R_a  =>  dtheta = Log(R_b R_a^T).
  dx.segment<3>(ImuState::kTheta) = so3::LogQuat(b.q_G_I * a.q_G_I.conjugate());
  dx.segment<3>(ImuState::kP) = b.p_G_I - a.p_G_I;
  dx.segment<3>(ImuState::kV) = b.v_G_I - a.v_G_I;
  dx.segment<3>(ImuState::kBg) = b.bg_rad_s - a.bg_rad_s;
  dx.segment<3>(ImuState::kBa) = b.ba_mps2 - a.ba_mps2;
  return dx;
}

void ImuState::BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  value_ = value_.BoxPlus(Eigen::Matrix<double, 15, 1>(dx.head<15>()));
}

}  // namespace tdvio

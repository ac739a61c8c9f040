#include "state/calibration_variables.h"

#include "math/so3.h"

namespace tdvio {

void Extrinsics::BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  q_ = LeftPerturb(q_, dx.segment<3>(kPhi));
  p_ += dx.segment<3>(kP);
}

void BoardGravity::BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  const Eigen::Vector3d dtheta(dx(0), dx(1), 0.0);
  R_ = so3::Orthonormalize(so3::Exp(dtheta) * R_);
}

}  // namespace tdvio

#include "state/variable.h"

#include "math/so3.h"

namespace tdvio {

Eigen::Quaterniond LeftPerturb(const Eigen::Quaterniond& q, const Eigen::Vector3d& dtheta) {
  return (so3::ExpQuat(dtheta) * q).normalized();
}

void PoseVariable::BoxPlus(const Eigen::Ref<const Eigen::VectorXd>& dx) {
  q_ = LeftPerturb(q_, dx.segment<3>(0));
  p_ += dx.segment<3>(3);
}

}  // namespace tdvio

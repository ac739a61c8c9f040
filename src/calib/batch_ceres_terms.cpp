#include "calib/batch_ceres_terms.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "math/so3.h"

namespace tdvio {
namespace calib {

using Eigen::Map;
using Eigen::Matrix;
using Eigen::Quaterniond;
using Eigen::RowMajor;
using Eigen::Vector3d;

bool PoseManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Map<const Quaterniond> q(x);
  Map<Quaterniond> q_out(x_plus_delta);
  q_out = (q * so3::ExpQuat(Vector3d(delta[0], delta[1], delta[2]))).normalized();
  for (int i = 0; i < 3; ++i) x_plus_delta[4 + i] = x[4 + i] + delta[3 + i];
  return true;
}

bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Map<Matrix<double, 7, 6, RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();  // lifted: the cost functions give d r / d tangent
  J.bottomRightCorner<3, 3>().setIdentity();
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Map<const Quaterniond> qy(y), qx(x);
  const Vector3d d = so3::LogQuat(qx.conjugate() * qy);
  for (int i = 0; i < 3; ++i) y_minus_x[i] = d[i];
  for (int i = 0; i < 3; ++i) y_minus_x[3 + i] = y[4 + i] - x[4 + i];
  return true;
}

bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Map<Matrix<double, 6, 7, RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.bottomRightCorner<3, 3>().setIdentity();
  return true;
}

bool GravityManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Map<const Quaterniond> q(x);
  Map<Quaterniond> q_out(x_plus_delta);
  q_out = (q * so3::ExpQuat(Vector3d(delta[0], delta[1], 0.0))).normalized();
  return true;
}

bool GravityManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Map<Matrix<double, 4, 2, RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<2, 2>().setIdentity();
  return true;
}

bool GravityManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Map<const Quaterniond> qy(y), qx(x);
  const Vector3d d = so3::LogQuat(qx.conjugate() * qy);
  y_minus_x[0] = d[0];
  y_minus_x[1] = d[1];
  return true;
}

bool GravityManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Map<Matrix<double, 2, 4, RowMajor>> J(jacobian);
  J.setZero();
  J.topLeftCorner<2, 2>().setIdentity();
  return true;
}

Vector3d GravityInBoard(const double* q_B_G, double gravity_mps2,
                        Matrix<double, 3, 2>* d_g_d_delta) {
  const Eigen::Matrix3d R_B_G = Map<const Quaterniond>(q_B_G).toRotationMatrix();
  const Vector3d g_G(0, 0, -gravity_mps2);
  // R_B_G Exp(d) g_G ~= R_B_G (g_G - [g_G]x d).
  if (d_g_d_delta != nullptr) *d_g_d_delta = (-R_B_G * so3::Skew(g_G)).leftCols<2>();
  return R_B_G * g_G;
}

NodeState NodeFromBlocks(const double* pose, const double* speed) {
  NodeState x;
  x.q_B_I = Map<const Quaterniond>(pose);
  x.p_B_I = Map<const Vector3d>(pose + 4);
  x.v_B_I = Map<const Vector3d>(speed);
  x.bg_rad_s = Map<const Vector3d>(speed + 3);
  x.ba_mps2 = Map<const Vector3d>(speed + 6);
  return x;
}

bool CornerCost::Evaluate(double const* const* parameters, double* residuals,
                          double** jacobians) const {
  const NodeState x = NodeFromBlocks(parameters[0], parameters[1]);
  const Map<const Quaterniond> q_C_I(parameters[2]);
  const Map<const Vector3d> p_C_I(parameters[2] + 4);
  const double td_s = parameters[3][0];
  const bool want = jacobians != nullptr;
  Eigen::Vector2d r;
  Matrix<double, 2, 6> J_pose, J_ext;
  Matrix<double, 2, 9> J_speed;
  Eigen::Vector2d J_td;
  if (!ReprojectionResidual(*camera_, m_, x, Quaterniond(q_C_I), Vector3d(p_C_I), td_s, &r,
                            want ? &J_pose : nullptr, want ? &J_speed : nullptr,
                            want ? &J_ext : nullptr, want ? &J_td : nullptr)) {
    return false;  // behind the camera: Ceres rejects the step
  }
  Map<Eigen::Vector2d> res(residuals);
  res = inv_sigma_ * r;
  if (!want) return true;
  if (jacobians[0] != nullptr) {
    Map<Matrix<double, 2, 7, RowMajor>> J(jacobians[0]);
    J.leftCols<3>() = inv_sigma_ * J_pose.leftCols<3>();
    J.col(3).setZero();
    J.rightCols<3>() = inv_sigma_ * J_pose.rightCols<3>();
  }
  if (jacobians[1] != nullptr) {
    Map<Matrix<double, 2, 9, RowMajor>> J(jacobians[1]);
    J = inv_sigma_ * J_speed;
  }
  if (jacobians[2] != nullptr) {
    Map<Matrix<double, 2, 7, RowMajor>> J(jacobians[2]);
    J.leftCols<3>() = inv_sigma_ * J_ext.leftCols<3>();
    J.col(3).setZero();
    J.rightCols<3>() = inv_sigma_ * J_ext.rightCols<3>();
  }
  if (jacobians[3] != nullptr) {
    Map<Eigen::Vector2d> J(jacobians[3]);
    J = inv_sigma_ * J_td;
  }
  return true;
}

ImuCost::ImuCost(Preintegrated pre, double gravity_mps2)
    : pre_(std::move(pre)), gravity_mps2_(gravity_mps2) {
  // A floor under the covariance keeps a very short interval's factor finite.
  Matrix<double, 9, 9> cov = pre_.covariance;
  cov.diagonal().array() += 1e-14;
  const Matrix<double, 9, 9> info = cov.inverse();
  const Eigen::LLT<Matrix<double, 9, 9>> llt(0.5 * (info + info.transpose()));
  sqrt_info_ = llt.matrixL().transpose();
}

bool ImuCost::Evaluate(double const* const* parameters, double* residuals,
                       double** jacobians) const {
  const NodeState xi = NodeFromBlocks(parameters[0], parameters[1]);
  const NodeState xj = NodeFromBlocks(parameters[2], parameters[3]);
  Matrix<double, 3, 2> d_g_d_delta;
  const Vector3d g_B = GravityInBoard(parameters[4], gravity_mps2_, &d_g_d_delta);
  const bool want = jacobians != nullptr;
  Matrix<double, 9, 6> J_pi, J_pj;
  Matrix<double, 9, 9> J_si, J_sj;
  Matrix<double, 9, 3> J_g;
  Matrix<double, 9, kImuIntrinsicsDim> J_in;
  const ImuIntrinsicsVector intrinsics = Map<const ImuIntrinsicsVector>(parameters[5]);
  const bool want_in = want && jacobians[5] != nullptr;
  const Matrix<double, 9, 1> r =
      ImuResidual(pre_, xi, xj, g_B, intrinsics, want ? &J_pi : nullptr, want ? &J_si : nullptr,
                  want ? &J_pj : nullptr, want ? &J_sj : nullptr, want ? &J_g : nullptr,
                  want_in ? &J_in : nullptr);
  Map<Matrix<double, 9, 1>> res(residuals);
  res = sqrt_info_ * r;
  if (!want) return true;
  auto pose_block = [&](const Matrix<double, 9, 6>& Jt, double* out) {
    Map<Matrix<double, 9, 7, RowMajor>> J(out);
    const Matrix<double, 9, 6> W = sqrt_info_ * Jt;
    J.leftCols<3>() = W.leftCols<3>();
    J.col(3).setZero();
    J.rightCols<3>() = W.rightCols<3>();
  };
  if (jacobians[0] != nullptr) pose_block(J_pi, jacobians[0]);
  auto speed_block = [&](const Matrix<double, 9, 9>& Jt, double* out) {
    Map<Matrix<double, 9, 9, RowMajor>> J(out);
    J = sqrt_info_ * Jt;
  };
  if (jacobians[1] != nullptr) speed_block(J_si, jacobians[1]);
  if (jacobians[2] != nullptr) pose_block(J_pj, jacobians[2]);
  if (jacobians[3] != nullptr) speed_block(J_sj, jacobians[3]);
  if (jacobians[4] != nullptr) {
    Map<Matrix<double, 9, 4, RowMajor>> J(jacobians[4]);
    J.setZero();
    J.leftCols<2>() = sqrt_info_ * J_g * d_g_d_delta;
  }
  if (want_in) {
    Map<Matrix<double, 9, kImuIntrinsicsDim, RowMajor>> J(jacobians[5]);
    J = sqrt_info_ * J_in;
  }
  return true;
}

bool IntrinsicsPriorCost::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  Map<ImuIntrinsicsVector> res(residuals);
  res = inv_sigma_.cwiseProduct(Map<const ImuIntrinsicsVector>(parameters[0]));
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Map<Matrix<double, kImuIntrinsicsDim, kImuIntrinsicsDim, RowMajor>> J(jacobians[0]);
    J = inv_sigma_.asDiagonal();
  }
  return true;
}

BiasWalkCost::BiasWalkCost(double dt_s, double gyro_random_walk, double accel_random_walk) {
  const double s = std::sqrt(std::max(dt_s, 1e-6));
  inv_sigma_.head<3>().setConstant(1.0 / (gyro_random_walk * s));
  inv_sigma_.tail<3>().setConstant(1.0 / (accel_random_walk * s));
}

bool BiasWalkCost::Evaluate(double const* const* parameters, double* residuals,
                            double** jacobians) const {
  for (int k = 0; k < 6; ++k) {
    residuals[k] = inv_sigma_[k] * (parameters[1][3 + k] - parameters[0][3 + k]);
  }
  if (jacobians == nullptr) return true;
  for (int b = 0; b < 2; ++b) {
    if (jacobians[b] == nullptr) continue;
    Map<Matrix<double, 6, 9, RowMajor>> J(jacobians[b]);
    J.setZero();
    for (int k = 0; k < 6; ++k) J(k, 3 + k) = (b == 0 ? -1.0 : 1.0) * inv_sigma_[k];
  }
  return true;
}

}  // namespace calib
}  // namespace tdvio

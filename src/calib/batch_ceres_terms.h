// The Ceres pieces of the batch calibration: the manifolds of its variables (rotations
// perturbed on the right, gravity as a 2-dof direction) and the cost functions over the
// residuals of batch_residuals.h, whitened. Internal to src/calib (Ceres is a private
// dependency of the library).
//
// Parameter blocks (ambient layout):
//   pose       [q_B_I (x y z w), p_B_I]        PoseManifold, tangent [dtheta_I, dp]
//   speed      [v_B_I, bg, ba]                 Euclidean 9
//   extrinsics [q_C_I (x y z w), p_C_I]        PoseManifold, tangent [dphi_I, dp_C]
//   td         [td_s]                          Euclidean 1
//   gravity    [q_B_G (x y z w)]               GravityManifold, g_B = R_B_G (0, 0, -g)
//   intrinsics [S_g, S_a, r_y, r_z]            Euclidean 21 (batch_preintegration.h)
// The manifolds' PlusJacobian is [I; 0] in the tangent's leading rows ("lifted"), so a
// cost function writes its tangent Jacobian into the leading columns of the ambient one.
#pragma once

#include <memory>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "calib/batch_preintegration.h"
#include "calib/batch_residuals.h"
#include "camera/camera_model.h"

namespace tdvio {
namespace calib {

/// q <- q Exp(d_theta), p <- p + d_p, on [qx qy qz qw px py pz].
class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// q_B_G <- q_B_G Exp((d0, d1, 0)): the direction of gravity in B (yaw about G z is not
/// observable and not a parameter).
class GravityManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 2; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// g_B of the gravity block and d g_B / d (d0, d1).
Eigen::Vector3d GravityInBoard(const double* q_B_G, double gravity_mps2,
                               Eigen::Matrix<double, 3, 2>* d_g_d_delta = nullptr);

/// One corner: blocks pose (7), speed (9), extrinsics (7), td (1); 2 residuals in sigmas.
class CornerCost final : public ceres::SizedCostFunction<2, 7, 9, 7, 1> {
 public:
  CornerCost(const CameraModel* camera, const CornerMeasurement& m, double sigma_px)
      : camera_(camera), m_(m), inv_sigma_(1.0 / sigma_px) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CameraModel* camera_;
  CornerMeasurement m_;
  double inv_sigma_;
};

/// Preintegrated IMU between nodes i and j: blocks pose_i, speed_i, pose_j, speed_j,
/// gravity, IMU intrinsics; 9 residuals whitened by the preintegration covariance.
class ImuCost final : public ceres::SizedCostFunction<9, 7, 9, 7, 9, 4, kImuIntrinsicsDim> {
 public:
  ImuCost(Preintegrated pre, double gravity_mps2);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Preintegrated pre_;
  double gravity_mps2_;
  Eigen::Matrix<double, 9, 9> sqrt_info_;  ///< L^T with L L^T = covariance^-1
};

/// Bias random walk between nodes i and j: blocks speed_i, speed_j; 6 residuals
/// (b_j - b_i) / (sigma_rw sqrt(dt)).
class BiasWalkCost final : public ceres::SizedCostFunction<6, 9, 9> {
 public:
  BiasWalkCost(double dt_s, double gyro_random_walk, double accel_random_walk);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Matrix<double, 6, 1> inv_sigma_;
};

/// Zero-mean prior on the IMU intrinsics: r = x / sigma per component.
class IntrinsicsPriorCost final : public ceres::SizedCostFunction<kImuIntrinsicsDim, kImuIntrinsicsDim> {
 public:
  explicit IntrinsicsPriorCost(const ImuIntrinsicsVector& sigma) : inv_sigma_(sigma.cwiseInverse()) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  ImuIntrinsicsVector inv_sigma_;
};

/// NodeState of blocks pose (7) and speed (9).
NodeState NodeFromBlocks(const double* pose, const double* speed);

}  // namespace calib
}  // namespace tdvio

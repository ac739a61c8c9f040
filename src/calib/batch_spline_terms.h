// The Ceres cost functions of the batch calibration's `spline` motion model
// (docs/math/batch_calibration.md, "Continuous-time motion (spline)"). Internal to src/calib.
//
// Parameter blocks (ambient layout, the manifolds of batch_ceres_terms.h):
//   pose knot  [q_B_I (x y z w), p_B_I]   PoseManifold (lifted), tangent [dtheta_I, dp_B]
//   bias knot  [bg (3), ba (3)]           Euclidean 6
//   extrinsics, td, gravity               as in the discrete model
// The pose's dependence on the knots (and on td through u) is differentiated with Ceres
// Jets seeded on the knots' tangents, so the Jacobians come out in the lifted layout the
// manifolds expect; the rest (the corner's projection, the biases, gravity) is analytic.
// tests/calib/batch_spline_terms_test.cpp checks every Jacobian against central differences.
#pragma once

#include <array>
#include <mutex>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/ceres.h>

#include "calib/batch_residuals.h"
#include "camera/camera_model.h"

namespace tdvio {
namespace calib {

/// Where a time sits on a spline: the segment's first control point and u there; dt_s the
/// knot spacing. For a corner, u is taken at td_lin_s and moves with td to first order
/// exactly (u(td) = u + (td - td_lin) / dt: the same segment's polynomial).
struct SplineAt {
  int segment = 0;
  double u = 0;
  double dt_s = 0.01;
};

/// The spline's pose at one frame's capture time t_cam + td, shared by the frame's corners:
/// the last evaluation is kept (keyed by the knots' and td's values) so that a frame's
/// ~100 corners evaluate the spline once per solver pass. Thread-safe (Ceres evaluates
/// residual blocks in parallel). The parameter layout is the corner's: K knots, extrinsics,
/// td.
template <int K>
class SplineFramePose {
 public:
  static constexpr int kCols = 6 * K + 1;  ///< the knots' tangents, then td
  using Jacobian = Eigen::Matrix<double, 6, kCols>;
  SplineFramePose(const Eigen::MatrixXd* Mc, const SplineAt& at, double td_lin_s)
      : Mc_(Mc), at_(at), td_lin_s_(td_lin_s) {}
  /// The pose (q_B_I, p_B_I) and, when D is given, the Jacobian of its tangent
  /// [dtheta_I (right), dp_B] with respect to the knots' tangents and td.
  void Evaluate(double const* const* parameters, Eigen::Quaterniond* q_B_I,
                Eigen::Vector3d* p_B_I, Jacobian* D) const;

 private:
  const Eigen::MatrixXd* Mc_;
  SplineAt at_;
  double td_lin_s_;
  mutable std::mutex mutex_;
  mutable bool valid_ = false, has_jacobian_ = false;
  mutable std::array<double, 7 * K + 1> key_{};
  mutable Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  mutable Eigen::Vector3d p_ = Eigen::Vector3d::Zero();
  mutable Jacobian D_ = Jacobian::Zero();
};

/// One board corner at the spline's pose at t_cam + td: blocks K pose knots (7 each),
/// extrinsics (7), td (1); 2 residuals in corner sigmas (the discrete model's
/// ReprojectionResidual at the spline's pose).
template <int K>
class SplineCornerCost final : public ceres::CostFunction {
 public:
  SplineCornerCost(const CameraModel* camera, const SplineFramePose<K>* pose,
                   const Eigen::Vector3d& p_B, const Eigen::Vector2d& uv_px, double sigma_px);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CameraModel* camera_;
  const SplineFramePose<K>* pose_;
  CornerMeasurement m_;
  double inv_sigma_;
};

/// One IMU sample against the spline: gyro w_m = w_I(t) + bg(t), accelerometer
/// a_m = R_B_I(t)^T (a_B(t) - g_B) + ba(t), each whitened by its discrete sigma.
/// Blocks K pose knots (7), K bias knots (6), gravity (4); 6 residuals [gyro, accel].
template <int K>
class SplineImuCost final : public ceres::CostFunction {
 public:
  SplineImuCost(const Eigen::Vector3d& w_m, const Eigen::Vector3d& a_m, double gyro_sigma,
                double accel_sigma, double gravity_mps2, const Eigen::MatrixXd* Mc,
                const SplineAt& pose_at, const Eigen::MatrixXd& M_bias, double bias_u);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  /// The whitened residual at the knots q, p (Jets or doubles), biases b, gravity g_B.
  template <typename T>
  Eigen::Matrix<T, 6, 1> ImuSampleResidual(const std::array<Eigen::Quaternion<T>, K>& q,
                                           const std::array<Eigen::Matrix<T, 3, 1>, K>& p,
                                           const T& u, const Eigen::Matrix<double, 6, 1>& b,
                                           const Eigen::Vector3d& g_B,
                                           Eigen::Quaternion<T>* q_B_I) const;
  Eigen::Vector3d w_m_, a_m_;
  double inv_sigma_g_, inv_sigma_a_, gravity_mps2_;
  const Eigen::MatrixXd* Mc_;
  SplineAt at_;
  Eigen::Matrix<double, K, 1> bias_weights_;
};

/// The biases' random walk on one segment of the bias spline: the exact integral
/// int ||db/dt||^2 / sigma_rw^2 dt over the segment as a sum of squares r = W c
/// (W from the Gram matrix of the basis' derivative, its null direction, a constant, left
/// out). Blocks K bias knots (6); 6 (K - 1) residuals.
class SplineBiasWalkCost final : public ceres::CostFunction {
 public:
  SplineBiasWalkCost(int order, double dt_s, double gyro_random_walk, double accel_random_walk);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  int order_;
  Eigen::MatrixXd W_;  ///< (order - 1) x order: W^T W = the Gram matrix (1/dt) int B'_j B'_l du
  Eigen::Matrix<double, 6, 1> inv_sigma_;
};

}  // namespace calib
}  // namespace tdvio

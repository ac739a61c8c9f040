// SLAM measurement model (Li & Mourikis 2014 sec. 5.1, eq. 23-27): every Jacobian of
// PredictLandmarkPixel against central differences — the IMU pose at t + td_hat, the
// extrinsics, td (eq. 26) and the landmark — at generic and at first-estimate linearisation
// points, and the behind-camera case.
#include "update/slam_measurement.h"

#include <gtest/gtest.h>

#include "math/so3.h"
#include "sim/sim_config.h"
#include "test_support/numeric_diff.h"

namespace tdvio {
namespace {

struct Scene {
  CameraModel camera{sim::CameraSimConfig::EurocIntrinsics()};
  ImuStateValue imu;
  Eigen::Vector3d w_I = Eigen::Vector3d(0.4, -0.9, 1.3);
  Eigen::Matrix3d R_C_I;
  Eigen::Vector3d p_C_I = Eigen::Vector3d(0.06, -0.02, 0.01);
  Eigen::Vector3d p_G_f;
};

// The camera looks along +y of G; the IMU frame is rotated off that, the point ~4 m ahead.
Scene MakeScene() {
  Scene s;
  s.imu.q_G_I = so3::ExpQuat(Eigen::Vector3d(-1.4, 0.2, 0.3));
  s.imu.p_G_I = Eigen::Vector3d(0.5, -1.0, 1.2);
  s.imu.v_G_I = Eigen::Vector3d(0.7, 0.3, -0.2);
  s.R_C_I = so3::Exp(Eigen::Vector3d(0.05, -0.03, 0.02));
  const Eigen::Matrix3d R_G_C = s.imu.q_G_I.toRotationMatrix() * s.R_C_I.transpose();
  const Eigen::Vector3d p_G_C = s.imu.p_G_I - R_G_C * s.p_C_I;
  s.p_G_f = p_G_C + R_G_C * Eigen::Vector3d(0.4, -0.3, 4.0);
  return s;
}

Eigen::Vector2d Pixel(const Scene& s, const ImuStateValue& imu, const Eigen::Matrix3d& R_C_I,
                      const Eigen::Vector3d& p_C_I, const Eigen::Vector3d& p_G_f) {
  Eigen::Vector2d uv;
  EXPECT_TRUE(PredictLandmarkPixel(s.camera, imu, imu, s.w_I, R_C_I, p_C_I, p_G_f, p_G_f, &uv));
  return uv;
}

TEST(SlamMeasurement, JacobiansMatchCentralDifferences) {
  const Scene s = MakeScene();
  Eigen::Vector2d uv;
  SlamObservationJacobians J;
  ASSERT_TRUE(PredictLandmarkPixel(s.camera, s.imu, s.imu, s.w_I, s.R_C_I, s.p_C_I, s.p_G_f,
                                   s.p_G_f, &uv, &J));
  EXPECT_LT((uv - Pixel(s, s.imu, s.R_C_I, s.p_C_I, s.p_G_f)).norm(), 1e-12);
  const double h = 1e-6;
  // IMU pose [dθ_G, dp_G_I], R_G_I = Exp(dθ) R_hat.
  const Eigen::MatrixXd num_pose = testing::NumericJacobian(
      [&](const Eigen::VectorXd& d) {
        ImuStateValue x = s.imu;
        x.q_G_I = (so3::ExpQuat(d.head<3>()) * s.imu.q_G_I).normalized();
        x.p_G_I += d.tail<3>();
        return Eigen::VectorXd(Pixel(s, x, s.R_C_I, s.p_C_I, s.p_G_f));
      },
      Eigen::VectorXd(Eigen::VectorXd::Zero(6)), h);
  EXPECT_TRUE(testing::JacobianNear(J.d_uv_d_imu_pose, num_pose, 1e-4, 1e-5))
      << testing::CompareJacobians(J.d_uv_d_imu_pose, num_pose);
  // Extrinsics [dφ_C, dp_C_I], R_C_I = Exp(dφ) R_hat.
  const Eigen::MatrixXd num_ex = testing::NumericJacobian(
      [&](const Eigen::VectorXd& d) {
        return Eigen::VectorXd(Pixel(s, s.imu, so3::Exp(Eigen::Vector3d(d.head<3>())) * s.R_C_I,
                                     s.p_C_I + d.tail<3>(), s.p_G_f));
      },
      Eigen::VectorXd(Eigen::VectorXd::Zero(6)), h);
  EXPECT_TRUE(testing::JacobianNear(J.d_uv_d_extrinsics, num_ex, 1e-4, 1e-5))
      << testing::CompareJacobians(J.d_uv_d_extrinsics, num_ex);
  // td: the image is taken at t + td_hat + dtd, where the IMU pose is R Exp(w dtd),
  // p + v dtd (+ second-order terms, which do not change the derivative at 0).
  const Eigen::Vector3d a_G(0.3, -0.5, 0.2);
  const Eigen::MatrixXd num_td = testing::NumericJacobian(
      [&](const Eigen::VectorXd& d) {
        ImuStateValue x = s.imu;
        x.q_G_I = (s.imu.q_G_I * so3::ExpQuat(Eigen::Vector3d(s.w_I * d(0)))).normalized();
        x.p_G_I += s.imu.v_G_I * d(0) + 0.5 * a_G * d(0) * d(0);
        return Eigen::VectorXd(Pixel(s, x, s.R_C_I, s.p_C_I, s.p_G_f));
      },
      Eigen::VectorXd(Eigen::VectorXd::Zero(1)), 1e-5);
  EXPECT_TRUE(testing::JacobianNear(J.d_uv_d_td, num_td, 1e-3, 1e-5))
      << testing::CompareJacobians(J.d_uv_d_td, num_td);
  // Landmark.
  const Eigen::MatrixXd num_f = testing::NumericJacobian(
      [&](const Eigen::VectorXd& d) {
        return Eigen::VectorXd(Pixel(s, s.imu, s.R_C_I, s.p_C_I, s.p_G_f + d));
      },
      Eigen::VectorXd(Eigen::VectorXd::Zero(3)), h);
  EXPECT_TRUE(testing::JacobianNear(J.d_uv_d_p_G_f, num_f, 1e-4, 1e-5))
      << testing::CompareJacobians(J.d_uv_d_p_G_f, num_f);
  // Not trivially small: the test can fail.
  EXPECT_GT(J.d_uv_d_td.norm(), 10.0);
  EXPECT_GT(J.d_uv_d_p_G_f.norm(), 10.0);
}

TEST(SlamMeasurement, JacobiansAreTakenAtTheLinearisationPoint) {
  const Scene s = MakeScene();
  ImuStateValue lin = s.imu;
  lin.q_G_I = (so3::ExpQuat(Eigen::Vector3d(0.02, -0.01, 0.03)) * s.imu.q_G_I).normalized();
  lin.p_G_I += Eigen::Vector3d(0.05, 0.02, -0.03);
  lin.v_G_I += Eigen::Vector3d(0.1, 0.0, 0.05);
  const Eigen::Vector3d f_lin = s.p_G_f + Eigen::Vector3d(0.1, -0.05, 0.2);
  Eigen::Vector2d uv, uv_at_lin, uv_est;
  SlamObservationJacobians J, J_at_lin;
  ASSERT_TRUE(PredictLandmarkPixel(s.camera, s.imu, lin, s.w_I, s.R_C_I, s.p_C_I, s.p_G_f, f_lin,
                                   &uv, &J));
  ASSERT_TRUE(PredictLandmarkPixel(s.camera, lin, lin, s.w_I, s.R_C_I, s.p_C_I, f_lin, f_lin,
                                   &uv_at_lin, &J_at_lin));
  ASSERT_TRUE(PredictLandmarkPixel(s.camera, s.imu, s.imu, s.w_I, s.R_C_I, s.p_C_I, s.p_G_f,
                                   s.p_G_f, &uv_est));
  EXPECT_LT((uv - uv_est).norm(), 1e-12);  // the residual at the estimate
  EXPECT_LT((J.d_uv_d_imu_pose - J_at_lin.d_uv_d_imu_pose).norm(), 1e-12);
  EXPECT_LT((J.d_uv_d_td - J_at_lin.d_uv_d_td).norm(), 1e-12);
  EXPECT_LT((J.d_uv_d_p_G_f - J_at_lin.d_uv_d_p_G_f).norm(), 1e-12);
  EXPECT_GT((uv_at_lin - uv_est).norm(), 1.0);  // the two points differ
}

TEST(SlamMeasurement, BehindTheCameraIsRefused) {
  const Scene s = MakeScene();
  const Eigen::Matrix3d R_G_C = s.imu.q_G_I.toRotationMatrix() * s.R_C_I.transpose();
  const Eigen::Vector3d p_G_C = s.imu.p_G_I - R_G_C * s.p_C_I;
  const Eigen::Vector3d behind = p_G_C + R_G_C * Eigen::Vector3d(0.1, 0.1, -2.0);
  Eigen::Vector2d uv;
  SlamObservationJacobians J;
  EXPECT_FALSE(PredictLandmarkPixel(s.camera, s.imu, s.imu, s.w_I, s.R_C_I, s.p_C_I, behind,
                                    behind, &uv, &J));
}

}  // namespace
}  // namespace tdvio

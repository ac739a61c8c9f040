// Trajectory derivatives against central differences, and the exact body rate.
#include <gtest/gtest.h>

#include <cmath>

#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/trajectory.h"
#include "test_support/numeric_diff.h"

namespace tdvio {
namespace sim {
namespace {

TEST(MotionAxisTest, DerivativesMatchCentralDifferences) {
  MotionAxis a;
  a.offset = 0.3;
  a.rate = -0.2;
  a.terms = {{1.5, 0.3, 0.2}, {0.2, 1.7, -1.0}};
  const double h = 1e-4;
  for (double t : {0.0, 0.37, 2.5, 11.0}) {
    // Evaluate(t) is f and its first three derivatives: each against the difference of the
    // one below it.
    const Eigen::Vector4d f = a.Evaluate(t);
    const Eigen::VectorXd df = testing::NumericDerivative([&](double s) { return a.Evaluate(s); }, t, h);
    for (int order = 1; order <= 3; ++order) {
      const double numeric = df(order - 1);
      EXPECT_NEAR(f(order), numeric, 1e-6 * (1.0 + std::abs(numeric))) << "order " << order;
    }
  }
  EXPECT_NEAR(a.Evaluate(0.0)(0), 0.3 + 1.5 * std::sin(0.2) + 0.2 * std::sin(-1.0), 1e-15);
}

void CheckTrajectory(const TrajectoryConfig& config, double duration_s) {
  const Trajectory traj(config);
  const double h = 1e-5;
  for (double t = 0.1; t < duration_s; t += duration_s / 37.0) {
    const TrajectoryState s = traj.Evaluate(t);
    // p, v, the rotation as Log(R(t)^T R(t')) and w, differentiated at t' = t. Body rate:
    // Log(R(t)^T R(t +- h)) = +-h w(t) + h^2/2 dw(t) + O(h^3), so the central difference is
    // w(t) + O(h^2).
    auto stacked = [&](double tt) {
      const TrajectoryState x = traj.Evaluate(tt);
      Eigen::Matrix<double, 12, 1> y;
      y << x.p_G_I, x.v_G_I, so3::Log(s.R_G_I.transpose() * x.R_G_I), x.w_I;
      return y;
    };
    const Eigen::VectorXd d = testing::NumericDerivative(stacked, t, h);
    const Eigen::Vector3d v_num = d.segment<3>(0), a_num = d.segment<3>(3);
    const Eigen::Vector3d w_num = d.segment<3>(6), dw_num = d.segment<3>(9);
    EXPECT_LT((s.v_G_I - v_num).norm(), 1e-6 * (1.0 + v_num.norm())) << "t=" << t;
    EXPECT_LT((s.a_G_I - a_num).norm(), 1e-6 * (1.0 + a_num.norm())) << "t=" << t;
    EXPECT_LT((s.w_I - w_num).norm(), 1e-7 * (1.0 + w_num.norm())) << "t=" << t;
    EXPECT_LT((s.dw_I - dw_num).norm(), 1e-5 * (1.0 + dw_num.norm())) << "t=" << t;
    EXPECT_LT((s.R_G_I.transpose() * s.R_G_I - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST(TrajectoryTest, SinusoidalDerivativesAndBodyRate) {
  CheckTrajectory(ScenarioConfig("lm-map").trajectory, 100.0);
  CheckTrajectory(ScenarioConfig("ks-board3").trajectory, 8.0);
}

TEST(TrajectoryTest, HeadingAlongVelocityDerivatives) {
  const SimulationConfig room = ScenarioConfig("lm-room");
  ASSERT_TRUE(room.trajectory.yaw_follows_velocity);
  CheckTrajectory(room.trajectory, 90.0);
  CheckTrajectory(ScenarioConfig("lm-loop").trajectory, 300.0);
}

TEST(TrajectoryTest, HeadingFollowsVelocityAndCameraLooksForward) {
  TrajectoryConfig c = ScenarioConfig("lm-room").trajectory;
  c.yaw_rad = MotionAxis();
  c.pitch_rad = MotionAxis();
  c.roll_rad = MotionAxis();
  const Trajectory traj(c);
  for (double t = 0.0; t < 90.0; t += 7.3) {
    const TrajectoryState s = traj.Evaluate(t);
    // The IMU z axis (the default mounting's forward axis) is along the horizontal velocity.
    Eigen::Vector3d v = s.v_G_I;
    v.z() = 0.0;
    const Eigen::Vector3d z_I_in_G = s.R_G_I.col(2);
    EXPECT_NEAR(z_I_in_G.dot(v.normalized()), 1.0, 1e-12) << "t=" << t;
    EXPECT_NEAR(s.R_G_I.col(0).z(), 1.0, 1e-12);  // IMU x up
  }
}

TEST(TrajectoryTest, ValidateRejectsBadMounting) {
  TrajectoryConfig c;
  EXPECT_EQ(c.validate(), "");
  c.R_Y_I(0, 0) = 2.0;
  EXPECT_NE(c.validate(), "");
}

}  // namespace
}  // namespace sim
}  // namespace tdvio

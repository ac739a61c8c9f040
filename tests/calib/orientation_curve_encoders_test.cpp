// Encoder target curves (sec. 4.2.3) and TD-ICP against them on simulated
// wheel-yaw and pan-tilt runs (the PR2 experiment of sec. 7 in simulation).
#include "calib/orientation_curve_encoders.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/calib/tdicp.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "calib/orientation_curve_board.h"
#include "eval/tdicp_monte_carlo.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "sim/encoder_sim.h"
#include "sim/simulator.h"
#include "test_support/numeric_diff.h"

namespace tdvio {
namespace {

TEST(EncoderCurves, YawHasOnlyTheZComponentAndPanTiltIsRzRy) {
  std::vector<EncoderSample> s(2);
  s[0].t_ns = 1;
  s[0].angles_rad = Eigen::Vector2d(0.7, -0.3);
  s[1].t_ns = 2;
  s[1].angles_rad = Eigen::Vector2d(-2.0, 0.4);
  const OrientationCurve yaw = YawCurve(s, 1e-3);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(yaw[i].rho.head<2>(), Eigen::Vector2d::Zero());  // unused components zero
    const Eigen::Matrix3d Rz =
        Eigen::AngleAxisd(s[i].angles_rad(0), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    EXPECT_LT((mrp::ToRotationMatrix(yaw[i].rho) - Rz).norm(), 1e-12);
    EXPECT_NEAR(yaw[i].cov_rad2(2, 2), 1e-6, 1e-15);
  }
  const OrientationCurve pt = PanTiltCurve(s, 2e-3);
  const auto R = [](double pan, double tilt) {
    return Eigen::Matrix3d(Eigen::AngleAxisd(pan, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()));
  };
  EXPECT_LT((mrp::ToRotationMatrix(pt[1].rho) - R(-2.0, 0.4)).norm(), 1e-12);
  // Covariance = sigma^2 J J^T with J = d Log(R^T R(pan, tilt)) / d(pan, tilt).
  const Eigen::Vector2d x(-2.0, 0.4);
  const Eigen::Matrix3d R0 = R(x(0), x(1));
  const Eigen::MatrixXd J = testing::NumericJacobian(
      [&](const Eigen::Vector2d& a) { return Eigen::VectorXd(so3::Log(R0.transpose() * R(a(0), a(1)))); },
      x, 1e-6);
  const Eigen::Matrix3d expected = 4e-6 * J * J.transpose();
  EXPECT_LT((pt[1].cov_rad2 - expected).norm(), 1e-10) << pt[1].cov_rad2 << "\n" << expected;
  s[1].t_ns = 1;
  EXPECT_THROW(YawCurve(s, 1e-3), InputError);
  EXPECT_THROW(PanTiltCurve(s, 0.0), InputError);
}

class EncoderTdIcp : public ::testing::TestWithParam<TdIcpSensor> {};

TEST_P(EncoderTdIcp, RecoversTheDelayAgainstTheCamera) {
  const TdIcpSensor sensor = GetParam();
  sim::SimulationConfig config = EncoderBoardConfig(3, sensor);
  config.time_offset.td0_s = -0.040;
  const sim::SimulatedRun run = sim::Simulate(config, 9);
  const bool wheel = sensor == TdIcpSensor::kWheelYaw;
  ASSERT_EQ(run.encoder.size(), run.dataset.groundtruth.size());
  const OrientationCurve target = EncoderCurve(sensor, run.encoder, 1e-3);
  const CameraModel camera(run.truth.calib.intrinsics);
  const BoardCurve source =
      BuildBoardCurve(camera, run.dataset.frames, run.dataset.landmarks, TdIcpBoardOptions());
  const Eigen::Quaterniond q_C_Y = run.truth.q_C_E;
  EXPECT_LT(so3::LogQuat(q_C_Y.conjugate() * Eigen::Quaterniond(run.truth.calib.q_C_I.toRotationMatrix() *
                                                                 config.trajectory.R_Y_I.transpose()))
                .norm(),
            1e-12);
  TdIcpOptions o;
  o.estimate_bias = false;
  const TdIcpResult r =
      RunTdIcp(source.curve, target, q_C_Y * so3::ExpQuat(Eigen::Vector3d(0.05, -0.05, 0.05)), o);
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_NEAR(r.td_s, -0.040, 1.5e-3);
  if (wheel) {  // only the yaw axis is observable
    EXPECT_LT(std::acos(std::min(1.0, (q_C_Y * Eigen::Vector3d::UnitZ()).dot(r.q_S_D * Eigen::Vector3d::UnitZ()))) *
                  kRadToDeg, 0.3);
  } else {
    EXPECT_LT(so3::LogQuat(q_C_Y.conjugate() * r.q_S_D).norm() * kRadToDeg, 0.3);
  }
}

// Trials of tdvio_tdicp_montecarlo --sensor wheel --seed 1 (set 2) in which the interpolated
// variant used to run its 100 iterations without converging: the fit drifted ~2 deg per
// iteration about the yaw axis (held weights), and the absolute rotation tolerance was out of
// reach of ICP's linear convergence (docs/RESULTS.md sec. 10.5).
TEST(EncoderTdIcpConvergence, WheelTrialsThatDidNotSettleConverge) {
  TdIcpMonteCarloOptions o;
  o.sensor = TdIcpSensor::kWheelYaw;
  o.seed = 1;
  for (int index : {1, 3, 7, 16, 20, 23}) {
    const TdIcpTrial t = RunTdIcpTrial(o, 2, index);
    EXPECT_TRUE(t.interpolated.ok) << "trial " << index;
    EXPECT_LT(t.interpolated.iterations, 30) << "trial " << index;
    EXPECT_LT(std::abs(t.interpolated.tau_error_s), 1.5e-3) << "trial " << index;
    EXPECT_LT(t.interpolated.rotation_error_deg, 0.3) << "trial " << index;
  }
}

INSTANTIATE_TEST_SUITE_P(Sensors, EncoderTdIcp,
                         ::testing::Values(TdIcpSensor::kWheelYaw, TdIcpSensor::kPanTilt));

}  // namespace
}  // namespace tdvio

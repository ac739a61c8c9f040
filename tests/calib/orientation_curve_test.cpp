// The TD-ICP curves: the IMU target curve (eq. 11 integration, rest bias, covariance) and the
// board source curve (corner residual Jacobian against central differences, PnP + Ceres
// pose and covariance against the simulator's truth).
#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "calib/orientation_curve_board.h"
#include "calib/orientation_curve_imu.h"
#include "camera/camera_model.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

sim::SimulatedRun KsBoard(int which, double td_s, uint64_t seed, bool noiseless = false) {
  sim::SimulationConfig c = sim::ScenarioConfig("ks-board" + std::to_string(which));
  c.time_offset.td0_s = td_s;
  if (noiseless) c = sim::Noiseless(c);
  return sim::Simulate(c, seed);
}

TEST(ImuCurve, IntegrationFollowsTheTrueOrientation) {
  const sim::SimulatedRun run = KsBoard(1, 0.0, 3, /*noiseless=*/true);
  ImuCurveOptions o;
  o.gyro_noise_density = 8.7e-4;
  // Noise-free but biased: give the curve the true bias through a fake rest test? No: the
  // bias is constant in the noiseless run, so integrate the bias-free rates.
  std::vector<ImuSample> imu = run.dataset.imu;
  for (ImuSample& s : imu) s.w_I_rad_s -= run.truth.bg0_rad_s;
  const ImuCurve curve = IntegrateImuCurve(imu, o);
  ASSERT_EQ(curve.curve.size(), imu.size());
  EXPECT_FALSE(curve.bias_from_rest);  // ks-board moves from the start
  const Eigen::Quaterniond q_G_I0 = run.dataset.groundtruth.front().q_G_I;
  double worst = 0;
  for (size_t k = 0; k < curve.curve.size(); k += 7) {
    GroundTruthSample gt;
    ASSERT_TRUE(InterpolateGroundTruth(run.dataset.groundtruth, curve.curve[k].t_ns, &gt));
    const Eigen::Quaterniond q_true = q_G_I0.conjugate() * gt.q_G_I;
    worst = std::max(worst, so3::LogQuat(q_true.conjugate() * mrp::ToQuaternion(curve.curve[k].rho)).norm());
  }
  // Linear rate between 100 Hz samples of a smooth motion: ~1e-4 rad over the 5 s.
  EXPECT_LT(worst, 3e-4) << "rad";
  // The covariance grows as the integrated noise: about q T at the end (5 s).
  const double var_end = curve.curve.back().cov_rad2.trace() / 3.0;
  EXPECT_NEAR(var_end, 8.7e-4 * 8.7e-4 * 1e-9 * (imu.back().t_ns - imu.front().t_ns), 0.2 * var_end);
  // d_delta_d_bg ~ -t I for small motion; at least its trace is -3 t within the rotation.
  EXPECT_LT(curve.curve.back().d_delta_d_bg.trace(), 0.0);
}

TEST(ImuCurve, BiasFromARestPeriod) {
  std::vector<ImuSample> imu;
  const Eigen::Vector3d bg(0.004, -0.003, 0.002);
  for (int k = 0; k < 300; ++k) {
    ImuSample s;
    s.t_ns = 1000000000LL + k * 5000000LL;
    s.w_I_rad_s = bg + (k > 250 ? Eigen::Vector3d(0.5, 0, 0) : Eigen::Vector3d::Zero());
    imu.push_back(s);
  }
  ImuCurveOptions o;
  const ImuCurve c = IntegrateImuCurve(imu, o);
  EXPECT_TRUE(c.bias_from_rest);
  EXPECT_LT((c.bg_rad_s - bg).norm(), 1e-12);
  // The rest part integrates to identity.
  EXPECT_LT(c.curve[200].rho.norm(), 1e-12);
  imu[10].t_ns = imu[9].t_ns;
  EXPECT_THROW(IntegrateImuCurve(imu, o), InputError);
}

TEST(BoardCurve, CornerResidualJacobianMatchesCentralDifferences) {
  const CameraModel camera(sim::CameraSimConfig::EurocIntrinsics());
  sim::SimRng rng = testing::TestRng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R0 = so3::Exp(0.3 * rng.Normal3());
    const Eigen::Vector3d p_B(0.3 * rng.Normal(), 0.3 * rng.Normal(), 0.0);
    Eigen::Matrix<double, 6, 1> x;
    x.head<3>() = 0.05 * rng.Normal3();
    x.tail<3>() = Eigen::Vector3d(0.05 * rng.Normal(), 0.05 * rng.Normal(), 1.0);
    const Eigen::Vector2d uv(380.0, 250.0);
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 6> J;
    ASSERT_TRUE(BoardCornerResidual(camera, R0, p_B, uv, x, &r, &J));
    const Eigen::MatrixXd num = testing::NumericJacobian(
        [&](const Eigen::Matrix<double, 6, 1>& xx) {
          Eigen::Vector2d rr;
          EXPECT_TRUE(BoardCornerResidual(camera, R0, p_B, uv, xx, &rr));
          return Eigen::VectorXd(rr);
        },
        x, 1e-6);
    EXPECT_TRUE(testing::JacobianNear(J, num, 1e-4, 1e-5)) << testing::CompareJacobians(J, num);
  }
}

TEST(BoardCurve, PosesAndCovarianceAgreeWithTheTruth) {
  const sim::SimulatedRun run = KsBoard(2, 0.0, 12);
  const CameraModel camera(run.truth.calib.intrinsics);
  BoardCurveOptions o;
  o.pixel_sigma_px = run.truth.pixel_noise_px;
  const BoardCurve curve = BuildBoardCurve(camera, run.dataset.frames, run.dataset.landmarks, o);
  ASSERT_GT(curve.frames_used, 0.9 * run.dataset.frames.size());
  // NEES of the orientation error against the truth R_B_C = R_B_G R_G_I R_I_C at capture.
  const Eigen::Quaterniond q_B_G(run.truth.T_G_B.rotation().transpose());
  double nees = 0;
  int n = 0;
  size_t f = 0;
  for (const OrientationSample& s : curve.curve) {
    while (run.dataset.frames[f].t_ns != s.t_ns) ++f;
    const int64_t t_imu = s.t_ns + static_cast<int64_t>(std::llround(run.truth.frame_td_s[f] * 1e9));
    GroundTruthSample gt;
    if (!InterpolateGroundTruth(run.dataset.groundtruth, t_imu, &gt)) continue;
    const Eigen::Quaterniond q_true = q_B_G * gt.q_G_I * run.truth.calib.q_C_I.conjugate();
    const Eigen::Vector3d e = so3::LogQuat(mrp::ToQuaternion(s.rho).conjugate() * q_true);
    nees += e.dot(s.cov_rad2.ldlt().solve(e));
    ++n;
  }
  ASSERT_GT(n, 50);
  nees /= n;
  EXPECT_GT(nees, 3.0 * 0.7);  // consistent: mean NEES ~ 3
  EXPECT_LT(nees, 3.0 * 1.4);
}

}  // namespace
}  // namespace tdvio

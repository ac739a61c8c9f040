// The batch calibration's residuals: every analytic Jacobian against central differences
// (right perturbations of the rotations, as the solver's manifolds apply them), the
// preintegration's bias Jacobians against re-integration, and the IMU residual at zero on a
// noiseless simulation (the model is right, not only its derivatives).
#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "calib/batch_preintegration.h"
#include "calib/batch_residuals.h"
#include "camera/camera_model.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace calib {
namespace {

using Eigen::Vector3d;
using Eigen::VectorXd;

NodeState PlusPose(NodeState x, const VectorXd& d) {
  x.q_B_I = (x.q_B_I * so3::ExpQuat(d.head<3>())).normalized();
  x.p_B_I += d.tail<3>();
  return x;
}
NodeState PlusSpeed(NodeState x, const VectorXd& d) {
  x.v_B_I += d.segment<3>(0);
  x.bg_rad_s += d.segment<3>(3);
  x.ba_mps2 += d.segment<3>(6);
  return x;
}

NodeState RandomNode(sim::SimRng* rng) {
  NodeState x;
  x.q_B_I = testing::RandomQuaternion(rng);
  x.p_B_I = rng->Normal3();
  x.v_B_I = rng->Normal3();
  x.bg_rad_s = 0.01 * rng->Normal3();
  x.ba_mps2 = 0.1 * rng->Normal3();
  return x;
}

TEST(BatchResiduals, ReprojectionJacobiansMatchCentralDifferences) {
  const CameraModel camera(sim::CameraSimConfig::EurocIntrinsics());
  sim::SimRng rng = testing::TestRng(19);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    NodeState x = RandomNode(&rng);
    x.v_B_I *= 0.5;
    const Eigen::Quaterniond q_C_I = testing::RandomQuaternion(&rng);
    const Vector3d p_C_I = 0.1 * rng.Normal3();
    CornerMeasurement m;
    m.w_m_rad_s = 2.0 * rng.Normal3();
    m.td_lin_s = 0.010;
    const double td_s = m.td_lin_s + 0.004;  // dt = 4 ms: the v, bg and td columns are not zero
    // A corner 1 m in front of the camera at its capture pose, near the optical axis.
    const Eigen::Matrix3d R_t = x.q_B_I.toRotationMatrix() *
                                so3::Exp((m.w_m_rad_s - x.bg_rad_s) * (td_s - m.td_lin_s));
    const Vector3d p_B_It = x.p_B_I + x.v_B_I * (td_s - m.td_lin_s);
    const Vector3d p_C(0.1 * rng.Normal(), 0.1 * rng.Normal(), 1.0);
    m.p_B = R_t * (q_C_I.conjugate() * (p_C - p_C_I)) + p_B_It;
    m.uv_px = Eigen::Vector2d(300, 200);

    Eigen::Vector2d r, J_td;
    Eigen::Matrix<double, 2, 6> J_pose, J_ext;
    Eigen::Matrix<double, 2, 9> J_speed;
    ASSERT_TRUE(ReprojectionResidual(camera, m, x, q_C_I, p_C_I, td_s, &r, &J_pose, &J_speed,
                                     &J_ext, &J_td));
    auto res = [&](const NodeState& y, const Eigen::Quaterniond& q, const Vector3d& p, double td) {
      Eigen::Vector2d out;
      EXPECT_TRUE(ReprojectionResidual(camera, m, y, q, p, td, &out));
      return VectorXd(out);
    };
    const double h = 1e-6;
    const Eigen::MatrixXd N_pose = testing::NumericJacobian(
        [&](const NodeState& y) { return res(y, q_C_I, p_C_I, td_s); }, x, 6, PlusPose, h);
    const Eigen::MatrixXd N_speed = testing::NumericJacobian(
        [&](const NodeState& y) { return res(y, q_C_I, p_C_I, td_s); }, x, 9, PlusSpeed, h);
    const Eigen::MatrixXd N_ext = testing::NumericJacobian(
        [&](const VectorXd& d) {
          return res(x, (q_C_I * so3::ExpQuat(d.head<3>())).normalized(), p_C_I + d.tail<3>(),
                     td_s);
        },
        VectorXd(VectorXd::Zero(6)), h);
    const VectorXd N_td =
        testing::NumericDerivative([&](double td) { return res(x, q_C_I, p_C_I, td); }, td_s, h);
    EXPECT_TRUE(testing::JacobianNear(J_pose, N_pose, 1e-4, 1e-5))
        << testing::CompareJacobians(J_pose, N_pose);
    EXPECT_TRUE(testing::JacobianNear(J_speed, N_speed, 1e-4, 1e-5))
        << testing::CompareJacobians(J_speed, N_speed);
    EXPECT_TRUE(testing::JacobianNear(J_ext, N_ext, 1e-4, 1e-5))
        << testing::CompareJacobians(J_ext, N_ext);
    EXPECT_TRUE(testing::JacobianNear(J_td, N_td, 1e-3, 1e-5))
        << testing::CompareJacobians(J_td, N_td);
    // The columns of the motion to the capture time carry real weight.
    EXPECT_GT(J_td.norm(), 10.0);
    EXPECT_GT(J_speed.leftCols<6>().norm(), 1e-2);
    ++checked;
  }
  EXPECT_EQ(checked, 20);
}

TEST(BatchResiduals, ReprojectionBehindTheCameraIsRefused) {
  const CameraModel camera(sim::CameraSimConfig::EurocIntrinsics());
  CornerMeasurement m;
  m.p_B = Vector3d(0, 0, -1);
  NodeState x;
  Eigen::Vector2d r(7, 7);
  EXPECT_FALSE(ReprojectionResidual(camera, m, x, Eigen::Quaterniond::Identity(),
                                    Vector3d::Zero(), 0.0, &r));
  EXPECT_EQ(r, Eigen::Vector2d(7, 7));
}

// A smooth, strongly rotating IMU stream of 0.2 s at 200 Hz.
std::vector<ImuSample> SyntheticImu() {
  std::vector<ImuSample> imu;
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.005 * k;
    ImuSample s;
    s.t_ns = 1000000000 + SecondsToNs(t);
    s.w_I_rad_s = Vector3d(2.0 * std::sin(3 * t), 1.5 * std::cos(2 * t), 0.5 + t);
    s.a_I_mps2 = Vector3d(1.0 + std::sin(5 * t), -2.0 * t, 9.81 + std::cos(4 * t));
    imu.push_back(s);
  }
  return imu;
}

ImuNoise TestNoise() {
  ImuNoise n;
  n.gyro_noise_density = 1.7e-4;
  n.accel_noise_density = 2.0e-3;
  n.gyro_random_walk = 2e-5;
  n.accel_random_walk = 3e-3;
  n.rate_hz = 200;
  return n;
}

ImuIntrinsicsVector SomeIntrinsics() {
  ImuIntrinsicsVector x;
  for (int i = 0; i < kImuIntrinsicsDim; ++i) x[i] = 0.003 * std::sin(1.0 + 2.0 * i);
  x.tail<6>() << 0.0, 0.01, 0.002, -0.005, 0.0, 0.015;  // r_y, r_z [m]
  return x;
}

TEST(BatchPreintegration, BiasAndIntrinsicsJacobiansMatchReintegration) {
  const std::vector<ImuSample> imu = SyntheticImu();
  const int64_t ti = imu.front().t_ns + 2500000, tj = imu.back().t_ns - 1000000;  // mid-sample ends
  const Vector3d bg(0.01, -0.02, 0.005), ba(0.1, 0.05, -0.2);
  const ImuIntrinsicsVector in0 = SomeIntrinsics();
  const Preintegrated p0 = Preintegrate(imu, ti, tj, bg, ba, TestNoise(), in0);
  EXPECT_NEAR(p0.dt_s, DtSeconds(tj, ti), 1e-12);
  auto increments = [&](const VectorXd& x) {
    const Preintegrated p = Preintegrate(imu, ti, tj, bg + x.head<3>(), ba + x.segment<3>(3),
                                         TestNoise(), in0 + x.tail<kImuIntrinsicsDim>());
    VectorXd out(9);
    out << so3::Log(p0.dR.transpose() * p.dR), p.dv, p.dp;
    return out;
  };
  const Eigen::MatrixXd N =
      testing::NumericJacobian(increments, VectorXd(VectorXd::Zero(kPreintCols)), 1e-6);
  Eigen::MatrixXd J(9, kPreintCols);
  J << p0.dR_dx, p0.dv_dx, p0.dp_dx;
  EXPECT_TRUE(testing::JacobianNear(J, N, 1e-6, 1e-4)) << testing::CompareJacobians(J, N);
  // Without the size effect the Jacobians are exact to the differences' accuracy.
  ImuIntrinsicsVector in_sm = in0;
  in_sm.tail<6>().setZero();
  const Preintegrated q0 = Preintegrate(imu, ti, tj, bg, ba, TestNoise(), in_sm);
  auto increments_sm = [&](const VectorXd& x) {
    ImuIntrinsicsVector in = in_sm + x.tail<kImuIntrinsicsDim>();
    const Preintegrated p = Preintegrate(imu, ti, tj, bg + x.head<3>(), ba + x.segment<3>(3),
                                         TestNoise(), in);
    VectorXd out(9);
    out << so3::Log(q0.dR.transpose() * p.dR), p.dv, p.dp;
    return out;
  };
  const Eigen::MatrixXd Nsm =
      testing::NumericJacobian(increments_sm, VectorXd(VectorXd::Zero(kPreintCols)), 1e-6);
  Eigen::MatrixXd Jsm(9, kPreintCols);
  Jsm << q0.dR_dx, q0.dv_dx, q0.dp_dx;
  EXPECT_TRUE(testing::JacobianNear(Jsm.leftCols(6 + kSizeEffectOffset),
                                    Nsm.leftCols(6 + kSizeEffectOffset), 1e-6, 1e-4))
      << testing::CompareJacobians(Jsm.leftCols(6 + kSizeEffectOffset),
                                   Nsm.leftCols(6 + kSizeEffectOffset));
  EXPECT_TRUE(testing::JacobianNear(Jsm.rightCols(6), Nsm.rightCols(6), 1e-6, 1e-4))
      << testing::CompareJacobians(Jsm.rightCols(6), Nsm.rightCols(6));
  EXPECT_GT(Jsm.rightCols(6).norm(), 1e-3);  // the size effect is excited
  // The covariance is symmetric positive definite and grows with the span.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(p0.covariance);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  const Preintegrated half = Preintegrate(imu, ti, ti + (tj - ti) / 2, bg, ba, TestNoise());
  EXPECT_LT(half.covariance.trace(), p0.covariance.trace());
}

// A quadratic signal is reconstructed exactly between samples by the cubic, from point samples
// and from period means (the box average undone); the linear interpolation is not.
TEST(BatchPreintegration, CubicReadingsReconstructQuadraticSignals) {
  const double dt = 0.01;
  auto f = [](double t) { return Vector3d(3 * t * t - t, -2 * t * t, 0.5 + t * t); };
  // Mean of f over [t - dt/2, t + dt/2] = f(t) + f'' dt^2 / 24.
  auto mean = [&](double t) { return Vector3d(f(t) + Vector3d(6, -4, 2) * dt * dt / 24.0); };
  std::vector<ImuSample> points, means;
  for (int k = 0; k <= 20; ++k) {
    ImuSample s;
    s.t_ns = SecondsToNs(k * dt);
    s.w_I_rad_s = s.a_I_mps2 = f(k * dt);
    points.push_back(s);
    s.w_I_rad_s = s.a_I_mps2 = mean(k * dt);
    means.push_back(s);
  }
  ImuInterpolation cubic;
  cubic.cubic = true;
  ImuInterpolation cubic_avg = cubic;
  cubic_avg.box_averaged = true;
  for (double t : {0.0333, 0.0571, 0.1249}) {
    const int64_t t_ns = SecondsToNs(t);
    const Vector3d truth = f(NsToSeconds(t_ns));
    EXPECT_LT((ImuReadingAt(points, t_ns, cubic).w_I_rad_s - truth).norm(), 1e-12);
    EXPECT_LT((ImuReadingAt(means, t_ns, cubic_avg).a_I_mps2 - truth).norm(), 1e-12);
    EXPECT_GT((ImuReadingAt(points, t_ns, ImuInterpolation{}).w_I_rad_s - truth).norm(), 1e-6);
    EXPECT_GT((ImuReadingAt(means, t_ns, cubic).a_I_mps2 - truth).norm(), 1e-5);
  }
}

TEST(BatchPreintegration, RejectsSpansTheImuDoesNotCover) {
  const std::vector<ImuSample> imu = SyntheticImu();
  EXPECT_THROW(Preintegrate(imu, imu.front().t_ns - 1, imu.back().t_ns, Vector3d::Zero(),
                            Vector3d::Zero(), TestNoise()),
               InputError);
  EXPECT_THROW(Preintegrate(imu, imu.back().t_ns, imu.front().t_ns, Vector3d::Zero(),
                            Vector3d::Zero(), TestNoise()),
               InputError);
}

TEST(BatchResiduals, ImuJacobiansMatchCentralDifferences) {
  const std::vector<ImuSample> imu = SyntheticImu();
  sim::SimRng rng = testing::TestRng(7);
  const Preintegrated pre =
      Preintegrate(imu, imu.front().t_ns, imu.back().t_ns, Vector3d(0.01, 0, 0),
                   Vector3d(0, 0.1, 0), TestNoise(), SomeIntrinsics());
  const ImuIntrinsicsVector in = SomeIntrinsics() + 0.002 * ImuIntrinsicsVector::Ones();
  for (int trial = 0; trial < 10; ++trial) {
    const NodeState xi = RandomNode(&rng), xj = RandomNode(&rng);
    const Vector3d g = 9.81 * testing::RandomUnitVector(&rng);
    Eigen::Matrix<double, 9, 6> J_pi, J_pj;
    Eigen::Matrix<double, 9, 9> J_si, J_sj;
    Eigen::Matrix<double, 9, 3> J_g;
    Eigen::Matrix<double, 9, kImuIntrinsicsDim> J_in;
    ImuResidual(pre, xi, xj, g, in, &J_pi, &J_si, &J_pj, &J_sj, &J_g, &J_in);
    const double h = 1e-6;
    auto f = [&](const NodeState& a, const NodeState& b, const Vector3d& gg) {
      return VectorXd(ImuResidual(pre, a, b, gg, in));
    };
    const Eigen::MatrixXd N_pi = testing::NumericJacobian(
        [&](const NodeState& y) { return f(y, xj, g); }, xi, 6, PlusPose, h);
    const Eigen::MatrixXd N_si = testing::NumericJacobian(
        [&](const NodeState& y) { return f(y, xj, g); }, xi, 9, PlusSpeed, h);
    const Eigen::MatrixXd N_pj = testing::NumericJacobian(
        [&](const NodeState& y) { return f(xi, y, g); }, xj, 6, PlusPose, h);
    const Eigen::MatrixXd N_sj = testing::NumericJacobian(
        [&](const NodeState& y) { return f(xi, y, g); }, xj, 9, PlusSpeed, h);
    const Eigen::MatrixXd N_g =
        testing::NumericJacobian([&](const Vector3d& gg) { return f(xi, xj, gg); }, g, h);
    EXPECT_TRUE(testing::JacobianNear(J_pi, N_pi, 1e-5, 1e-4)) << testing::CompareJacobians(J_pi, N_pi);
    EXPECT_TRUE(testing::JacobianNear(J_si, N_si, 1e-5, 1e-4)) << testing::CompareJacobians(J_si, N_si);
    EXPECT_TRUE(testing::JacobianNear(J_pj, N_pj, 1e-5, 1e-4)) << testing::CompareJacobians(J_pj, N_pj);
    EXPECT_TRUE(testing::JacobianNear(J_sj, N_sj, 1e-5, 1e-4)) << testing::CompareJacobians(J_sj, N_sj);
    EXPECT_TRUE(testing::JacobianNear(J_g, N_g, 1e-5, 1e-4)) << testing::CompareJacobians(J_g, N_g);
    const Eigen::MatrixXd N_in = testing::NumericJacobian(
        [&](const VectorXd& x) {
          return VectorXd(ImuResidual(pre, xi, xj, g, ImuIntrinsicsVector(in + x)));
        },
        VectorXd(VectorXd::Zero(kImuIntrinsicsDim)), h);
    EXPECT_TRUE(testing::JacobianNear(J_in, N_in, 1e-5, 1e-4)) << testing::CompareJacobians(J_in, N_in);
  }
}

// On a noiseless simulation the true states make the preintegrated residual (nearly) zero:
// the preintegration, the gravity sign and the frames are right, not only the derivatives.
TEST(BatchResiduals, ImuResidualVanishesAtTheTruthOfANoiselessSimulation) {
  sim::SimulationConfig config = sim::Noiseless(sim::ScenarioConfig("ks-board1"));
  config.imu.rate_hz = 500;  // the midpoint rule's error is O(dt^2)
  const sim::SimulatedRun run = sim::Simulate(config, 3);
  const std::vector<GroundTruthSample>& gt = run.dataset.groundtruth;
  ASSERT_GT(gt.size(), 100u);
  const Eigen::Matrix3d R_B_G = run.truth.T_G_B.linear().transpose();
  const Vector3d g_B = R_B_G * Vector3d(0, 0, -run.truth.gravity_mps2);
  auto node = [&](const GroundTruthSample& s) {
    NodeState x;
    x.q_B_I = Eigen::Quaterniond(R_B_G * s.q_G_I.toRotationMatrix());
    x.p_B_I = run.truth.T_G_B.inverse() * s.p_G_I;
    x.v_B_I = R_B_G * s.v_G_I;
    x.bg_rad_s = s.bg_rad_s;
    x.ba_mps2 = s.ba_mps2;
    return x;
  };
  ASSERT_TRUE(gt.front().has_velocity);
  int checked = 0;
  for (size_t k = 10; k + 40 < gt.size(); k += 37) {
    const size_t j = k + 27;  // ~0.054 s at 500 Hz
    const Preintegrated pre = Preintegrate(run.dataset.imu, gt[k].t_ns, gt[j].t_ns,
                                           gt[k].bg_rad_s, gt[k].ba_mps2, TestNoise());
    const Eigen::Matrix<double, 9, 1> r =
        ImuResidual(pre, node(gt[k]), node(gt[j]), g_B, ImuIntrinsicsVector::Zero());
    EXPECT_LT(r.head<3>().norm(), 2e-4) << "rotation residual at sample " << k;
    EXPECT_LT(r.segment<3>(3).norm(), 2e-3) << "velocity residual at sample " << k;
    EXPECT_LT(r.tail<3>().norm(), 1e-4) << "position residual at sample " << k;
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

}  // namespace
}  // namespace calib
}  // namespace tdvio

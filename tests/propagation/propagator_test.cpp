#include "propagation/propagator.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include <gtest/gtest.h>

#include "filter/synthetic_motion.h"
#include "math/so3.h"
#include "state/state_helper.h"
#include "test_support/numeric_diff.h"

namespace tdvio {
namespace {

using testing_motion::MakeImu;
using testing_motion::Motion;

ImuNoise Noise() {
  ImuNoise n;
  n.gyro_noise_density = 1.7e-4;
  n.gyro_random_walk = 2e-5;
  n.accel_noise_density = 2e-3;
  n.accel_random_walk = 3e-3;
  n.rate_hz = 200;
  return n;
}

ImuBuffer Buffer(const std::vector<ImuSample>& s) {
  ImuBuffer b;
  for (const ImuSample& x : s) EXPECT_EQ(b.Add(x), ImuAddResult::kAccepted);
  return b;
}

TEST(IntegrateRotation, ConstantRateIsExact) {
  const Eigen::Vector3d w(0.3, -1.2, 2.0);
  const double dt = 0.01;
  const Eigen::Quaterniond q = IntegrateRotation(w, w, dt);
  EXPECT_LT(so3::LogQuat(q * so3::ExpQuat(w * dt).conjugate()).norm(), 1e-10);
}

// Reference: product of many tiny exponentials at the midpoint rate.
Eigen::Quaterniond FineRotation(const Eigen::Vector3d& w0, const Eigen::Vector3d& w1, double dt) {
  Eigen::Quaterniond ref = Eigen::Quaterniond::Identity();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double tm = (i + 0.5) / n;
    ref = ref * so3::ExpQuat(((1 - tm) * w0 + tm * w1) * dt / n);
  }
  return ref;
}

TEST(IntegrateRotation, LinearRateMatchesFineIntegration) {
  // Realistic step: 3.5 rad/s, rate changing by 0.5 rad/s within 5 ms.
  const Eigen::Vector3d w0(0.5, -1.0, 3.3), w1(0.8, -1.3, 3.1);
  EXPECT_LT(so3::LogQuat(IntegrateRotation(w0, w1, 0.005) * FineRotation(w0, w1, 0.005).conjugate()).norm(),
            1e-9);
  // Fifth-order local error: halving dt at the same angular acceleration gains > 16x.
  const Eigen::Vector3d a(-200, 300, -200);  // rad/s^2 (extreme)
  double err[2];
  for (int k = 0; k < 2; ++k) {
    const double dt = 0.01 / (1 << k);
    const Eigen::Vector3d w1k = w0 + a * dt;
    err[k] = so3::LogQuat(IntegrateRotation(w0, w1k, dt) * FineRotation(w0, w1k, dt).conjugate()).norm();
  }
  EXPECT_LT(err[0], 1e-6);
  EXPECT_GT(err[0], 16 * err[1]) << err[0] << " " << err[1];
}

TEST(ImuBuffer, RejectsOutOfOrderAndNonFinite) {
  ImuBuffer b;
  ImuSample s;
  s.t_ns = 100;
  EXPECT_EQ(b.Add(s), ImuAddResult::kAccepted);
  EXPECT_EQ(b.Add(s), ImuAddResult::kOutOfOrder);
  s.t_ns = 50;
  EXPECT_EQ(b.Add(s), ImuAddResult::kOutOfOrder);
  s.t_ns = 200;
  s.a_I_mps2.x() = std::nan("");
  EXPECT_EQ(b.Add(s), ImuAddResult::kNonFinite);
  EXPECT_EQ(b.size(), 1u);
}

TEST(ImuBuffer, InterpolatesLinearlyAndBetweenHasEndpoints) {
  ImuBuffer b;
  ImuSample a, c;
  a.t_ns = 1000;
  a.w_I_rad_s = Eigen::Vector3d(1, 2, 3);
  c.t_ns = 2000;
  c.w_I_rad_s = Eigen::Vector3d(3, 2, 1);
  c.a_I_mps2 = Eigen::Vector3d(10, 0, 0);
  b.Add(a);
  b.Add(c);
  const ImuSample m = b.Interpolate(1250);
  EXPECT_NEAR((m.w_I_rad_s - Eigen::Vector3d(1.5, 2, 2.5)).norm(), 0, 1e-12);
  EXPECT_NEAR(m.a_I_mps2.x(), 2.5, 1e-12);
  const std::vector<ImuSample> s = b.Between(1100, 1900);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.front().t_ns, 1100);
  EXPECT_EQ(s.back().t_ns, 1900);
  EXPECT_FALSE(b.Covers(2001));
  EXPECT_TRUE(b.Between(900, 1500).empty());
}

TEST(Propagator, NoiselessImuReproducesKnownMotion) {
  const Motion m;
  const int64_t dt = 5000000;  // 200 Hz
  const ImuBuffer b = Buffer(MakeImu(m, 0, SecondsToNs(20.0), dt));
  Propagator prop(PropagatorOptions(), Noise());
  const int64_t t0 = 1234567, t1 = SecondsToNs(19.0) + 777;  // both between samples
  ImuStateValue x1;
  const PropagationResult r = prop.PredictValue(b, m.State(t0), t0, t1, &x1);
  ASSERT_TRUE(r.ok) << r.message;
  const ImuStateValue xt = m.State(t1);
  // Linear interpolation of the samples limits accuracy (O(dt^2) per step).
  EXPECT_LT(so3::LogQuat(x1.q_G_I * xt.q_G_I.conjugate()).norm(), 1e-4);
  EXPECT_LT((x1.v_G_I - xt.v_G_I).norm(), 2e-3);
  EXPECT_LT((x1.p_G_I - xt.p_G_I).norm(), 2e-2);
  EXPECT_LT((r.w_I_rad_s - m.w_I(NsToSeconds(t1))).norm(), 1e-4);
  EXPECT_EQ(r.gaps, 0);
}

TEST(Propagator, ErrorShrinksAtSecondOrderWithRate) {
  const Motion m;
  double err[2];
  const int64_t dts[2] = {10000000, 5000000};
  for (int k = 0; k < 2; ++k) {
    const ImuBuffer b = Buffer(MakeImu(m, 0, SecondsToNs(6.0), dts[k]));
    Propagator prop(PropagatorOptions(), Noise());
    ImuStateValue x1;
    ASSERT_TRUE(prop.PredictValue(b, m.State(0), 0, SecondsToNs(5.0), &x1).ok);
    err[k] = (x1.p_G_I - m.State(SecondsToNs(5.0)).p_G_I).norm();
  }
  EXPECT_LT(err[1], 0.35 * err[0]) << err[0] << " " << err[1];
}

// Phi against numerically propagated perturbations (central differences in the error
// convention), over one step and over many steps.
void CheckPhi(int64_t t0, int64_t t1) {
  const Motion m;
  const ImuBuffer b = Buffer(MakeImu(m, 0, SecondsToNs(3.0), 5000000));
  Propagator prop(PropagatorOptions(), Noise());
  ImuStateValue x0 = m.State(t0);
  x0.bg_rad_s = Eigen::Vector3d(0.01, -0.02, 0.005);
  x0.ba_mps2 = Eigen::Vector3d(0.1, 0.05, -0.2);
  ImuStateValue x1;
  Matrix15d Phi;
  ASSERT_TRUE(prop.PredictValue(b, x0, t0, t1, &x1, &Phi).ok);
  // The propagated error x(t1) ⊟ x1 as a function of the start x0 ⊞ dx.
  auto propagated_error = [&](const ImuStateValue& x) {
    ImuStateValue x_end;
    EXPECT_TRUE(prop.PredictValue(b, x, t0, t1, &x_end).ok);
    return ImuStateValue::BoxMinus(x_end, x1);
  };
  const Eigen::MatrixXd num = testing::NumericJacobian(
      propagated_error, x0, 15,
      [](const ImuStateValue& x, const Eigen::VectorXd& dx) {
        return x.BoxPlus(Eigen::Matrix<double, 15, 1>(dx));
      },
      1e-6);
  const double dt = NsToSeconds(t1 - t0);
  // Phi is a quadrature of the exact transition: allow O(dt^3) in the bias blocks.
  EXPECT_TRUE(testing::JacobianNear(Phi, num, 1e-6, 1e-4)) << "Phi over dt=" << dt;
}

TEST(Propagator, PhiMatchesPerturbedPropagationOneStep) { CheckPhi(1000000000, 1005000000); }
TEST(Propagator, PhiMatchesPerturbedPropagationPartialStep) { CheckPhi(1001234567, 1003456789); }
TEST(Propagator, PhiMatchesPerturbedPropagationManySteps) { CheckPhi(1000000000, 1500000000); }

TEST(Propagator, StaticNoiseGrowsLikeContinuousModel) {
  // At rest with R = I the orientation error is a random walk driven by n_g and the bias:
  // var(theta) = sg^2 T + swg^2 T^3 / 3 per axis; var(v) similarly from n_a and n_wa.
  Motion m;
  m.scale = 0;
  const ImuNoise n = Noise();
  const ImuBuffer b = Buffer(MakeImu(m, 0, SecondsToNs(11.0), 5000000));
  Propagator prop(PropagatorOptions(), n);
  ImuStateValue x1;
  Matrix15d Phi, Q;
  const double T = 10.0;
  ASSERT_TRUE(prop.PredictValue(b, m.State(0), 0, SecondsToNs(T), &x1, &Phi, &Q).ok);
  const double var_th = n.gyro_noise_density * n.gyro_noise_density * T +
                        n.gyro_random_walk * n.gyro_random_walk * T * T * T / 3;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(Q(i, i), var_th, 0.01 * var_th);
  const double var_bg = n.gyro_random_walk * n.gyro_random_walk * T;
  EXPECT_NEAR(Q(9, 9), var_bg, 1e-3 * var_bg);
  // z velocity: only accel noise + accel bias walk (no tilt coupling along gravity).
  const double var_vz = n.accel_noise_density * n.accel_noise_density * T +
                        n.accel_random_walk * n.accel_random_walk * T * T * T / 3;
  EXPECT_NEAR(Q(8, 8), var_vz, 0.01 * var_vz);
  EXPECT_LT((Q - Q.transpose()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix15d>(Q).eigenvalues().minCoeff(), 0.0);
}

TEST(Propagator, ReportsGapsAndUncoveredTargetsWithoutNan) {
  const Motion m;
  std::vector<ImuSample> s = MakeImu(m, 0, SecondsToNs(2.0), 5000000);
  // Remove 0.5 s of samples.
  s.erase(std::remove_if(s.begin(), s.end(),
                         [](const ImuSample& x) { return x.t_ns > 800000000 && x.t_ns < 1300000000; }),
          s.end());
  const ImuBuffer b = Buffer(s);
  Propagator prop(PropagatorOptions(), Noise());
  ImuStateValue x1;
  PropagationResult r = prop.PredictValue(b, m.State(0), 0, SecondsToNs(1.5), &x1);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.gaps, 1);
  EXPECT_NE(r.message.find("gap"), std::string::npos);
  EXPECT_TRUE(x1.p_G_I.allFinite());
  r = prop.PredictValue(b, m.State(0), 0, SecondsToNs(5.0), &x1);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("does not cover"), std::string::npos);
  r = prop.PredictValue(b, m.State(0), SecondsToNs(1.0), SecondsToNs(0.5), &x1);
  EXPECT_FALSE(r.ok);
}

TEST(Propagator, PropagatesCovarianceAndRandomWalkTd) {
  const Motion m;
  const ImuBuffer b = Buffer(MakeImu(m, 0, SecondsToNs(2.0), 5000000));
  PropagatorOptions po;
  po.td_model = TdModel::kRandomWalk;
  po.td_random_walk_sigma = 1e-3;
  Propagator prop(po, Noise());
  State st(m.State(0), Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, 0);
  StateHelper::AddToCovariance(&st, &st.imu(), 1e-4 * Eigen::MatrixXd::Identity(15, 15));
  StateHelper::AddToCovariance(&st, &st.extrinsics(), 1e-3 * Eigen::MatrixXd::Identity(6, 6));
  StateHelper::AddToCovariance(&st, &st.td(), 1e-4 * Eigen::MatrixXd::Identity(1, 1));
  const PropagationResult r = prop.Propagate(b, SecondsToNs(1.5), &st);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(st.t_ns(), SecondsToNs(1.5));
  EXPECT_NEAR(st.covariance()(st.td().id(), st.td().id()), 1e-4 + 1e-6 * 1.5, 1e-12);
  EXPECT_NEAR(st.covariance()(st.extrinsics().id(), st.extrinsics().id()), 1e-3, 1e-15);
  EXPECT_NO_THROW(StateHelper::CheckCovariance(st, "test"));
  // The IMU block equals Phi P0 Phi^T + Q.
  ImuStateValue x1;
  Matrix15d Phi, Q;
  ASSERT_TRUE(prop.PredictValue(b, m.State(0), 0, SecondsToNs(1.5), &x1, &Phi, &Q).ok);
  const Matrix15d expect = 1e-4 * Phi * Phi.transpose() + Q;
  EXPECT_LT((st.Covariance(st.imu()) - expect).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace tdvio

// Tests of tdvio::quat: linear-gyro integration and the JPL <-> Hamilton convention.
#include "math/quaternion.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "math/so3.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace quat {
namespace {

double QuatAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return so3::LogQuat(a.inverse() * b).norm();
}

TEST(QuaternionIntegration, FixedAxisIsExact) {
  const Eigen::Vector3d u = Eigen::Vector3d(0.3, -0.7, 0.2).normalized();
  const Eigen::Quaterniond q0 = so3::ExpQuat(Eigen::Vector3d(0.1, 0.2, -0.3));
  const double dt = 0.05;
  const Eigen::Vector3d w0 = 1.0 * u, w1 = 3.5 * u;
  const Eigen::Quaterniond q1 = IntegrateLinearGyro(q0, w0, w1, dt);
  const Eigen::Quaterniond expect = q0 * so3::ExpQuat(0.5 * (1.0 + 3.5) * dt * u);
  EXPECT_LT(QuatAngle(q1, expect), 1e-15);
}

TEST(QuaternionIntegration, MatchesFineRk4AndCommutatorHelps) {
  sim::SimRng rng = testing::TestRng(11);
  const double dt = 0.005;  // 200 Hz, as the EuRoC ADIS16448
  double max_err = 0.0, max_err_no_comm = 0.0;
  for (int i = 0; i < 200; ++i) {
    // Normals of sigma 2.
    const Eigen::Quaterniond q0 = so3::ExpQuat(2.0 * rng.Normal3() * 0.5);
    const Eigen::Vector3d w0 = 2.0 * rng.Normal3();
    // Strong but physical: up to ~|w| 6 rad/s and ~100 rad/s^2 angular acceleration.
    const Eigen::Vector3d w1 = w0 + 0.25 * 2.0 * rng.Normal3();
    const Eigen::Quaterniond ref = IntegrateLinearGyroRk4(q0, w0, w1, dt, 200);
    const Eigen::Quaterniond magnus = IntegrateLinearGyro(q0, w0, w1, dt);
    const Eigen::Quaterniond no_comm = q0 * so3::ExpQuat(0.5 * (w0 + w1) * dt);
    max_err = std::max(max_err, QuatAngle(ref, magnus));
    max_err_no_comm = std::max(max_err_no_comm, QuatAngle(ref, no_comm));
  }
  EXPECT_LT(max_err, 1e-8) << "no_comm " << max_err_no_comm;
  // The commutator term is what makes it better than the trapezoid rotation vector.
  EXPECT_GT(max_err_no_comm, 100.0 * max_err);
}

TEST(QuaternionIntegration, GlobalErrorIsFourthOrder) {
  // Integrate w(t) = [sin 3t, cos 2t, 0.5 t] over 1 s with piecewise-linear samples at
  // step h and at h/2: compared with a much finer RK4 of the same piecewise-linear rate,
  // the error must drop ~16x (4th order) -- fixed-axis exactness is not enough for this.
  auto w = [](double t) { return Eigen::Vector3d(3.0 * std::sin(3 * t), 2.0 * std::cos(2 * t), 0.5 * t); };
  auto run = [&](int steps, bool rk4) {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    const double h = 1.0 / steps;
    for (int k = 0; k < steps; ++k) {
      // Rate linear within [t_k, t_k + h] between w(t_k) and w(t_k + h), halved grid
      // uses the same interpolant (midpoint sample of the linear segment) for comparison.
      q = rk4 ? IntegrateLinearGyroRk4(q, w(k * h), w((k + 1) * h), h, 50)
              : IntegrateLinearGyro(q, w(k * h), w((k + 1) * h), h);
    }
    return q;
  };
  const Eigen::Quaterniond ref20 = run(20, true), ref40 = run(40, true);
  const double e20 = QuatAngle(run(20, false), ref20);
  const double e40 = QuatAngle(run(40, false), ref40);
  EXPECT_GT(e20, 0.0);
  EXPECT_GT(e20 / e40, 12.0) << "e20=" << e20 << " e40=" << e40;
  EXPECT_LT(e40, 1e-6);
}

TEST(QuaternionIntegration, Rk4ConvergesToMagnusForSmallSteps) {
  const Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d w0(1.0, -2.0, 0.5), w1(-1.5, 0.5, 2.0);
  const double dt = 0.002;
  EXPECT_LT(QuatAngle(IntegrateLinearGyroRk4(q0, w0, w1, dt, 1),
                      IntegrateLinearGyroRk4(q0, w0, w1, dt, 100)), 2e-9);
  // Zero step is the identity.
  EXPECT_LT(QuatAngle(IntegrateLinearGyro(q0, w0, w1, 0.0), q0), 1e-16);
}

// ---- JPL <-> Hamilton ---------------------------------------------------------------

TEST(JplHamilton, SameComponentsTransposedMatrix) {
  sim::SimRng rng = testing::TestRng(12);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Quaterniond q = testing::RandomQuaternion(&rng);
    const JplQuaternion j = HamiltonToJpl(q);
    EXPECT_EQ(j(0), q.x());
    EXPECT_EQ(j(3), q.w());
    EXPECT_LT((JplToRotationMatrix(j) - q.toRotationMatrix().transpose()).norm(), 1e-14);
    EXPECT_EQ(JplToHamilton(j).coeffs(), q.coeffs());
  }
}

TEST(JplHamilton, PinnedExampleIGqIsHamiltonqGI) {
  // The IMU is yawed +90 deg in G: its x axis points along G's y axis.
  // Hamilton q_G_I maps I coordinates to G: R_G_I * e_x = e_y.
  const Eigen::Quaterniond q_G_I(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  EXPECT_LT((q_G_I * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  // Li & Mourikis' ^I_G q (JPL): C(^I_G q) = ^I_G R maps G coordinates to I: G's y axis
  // is the IMU's x axis.
  const JplQuaternion q_I_G_jpl = HamiltonToJpl(q_G_I);
  EXPECT_LT((JplToRotationMatrix(q_I_G_jpl) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX()).norm(),
            1e-15);
  // Its components, written out: [0, 0, sin(pi/4), cos(pi/4)] (vector first).
  EXPECT_NEAR(q_I_G_jpl(2), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q_I_G_jpl(3), std::sqrt(0.5), 1e-15);
}

TEST(JplHamilton, ProductOrderReverses) {
  sim::SimRng rng = testing::TestRng(13);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Quaterniond a = testing::RandomQuaternion(&rng);
    const Eigen::Quaterniond b = testing::RandomQuaternion(&rng);
    const JplQuaternion ja = HamiltonToJpl(a), jb = HamiltonToJpl(b);
    // JPL p (x) q == Hamilton q (x) p, component-wise.
    EXPECT_LT((JplMultiply(ja, jb) - HamiltonToJpl(b * a)).norm(), 1e-15);
    // C(p (x) q) = C(p) C(q): ^A_C q = ^A_B q (x) ^B_C q.
    EXPECT_LT((JplToRotationMatrix(JplMultiply(ja, jb)) -
               JplToRotationMatrix(ja) * JplToRotationMatrix(jb)).norm(), 1e-14);
  }
}

TEST(JplHamilton, KinematicsEq7MatchHamilton) {
  // Hamilton q_G_I(t) = q0 (x) Exp(w t) with constant body rate w; its JPL form must satisfy
  // Li & Mourikis eq. 7/13: d/dt ^I_G q = 1/2 Omega(w) ^I_G q.
  const Eigen::Quaterniond q0 = so3::ExpQuat(Eigen::Vector3d(0.4, -0.2, 1.1));
  const Eigen::Vector3d w(0.7, -1.3, 0.4);
  const double t = 0.3, h = 1e-6;
  auto jpl_at = [&](double s) { return HamiltonToJpl(q0 * so3::ExpQuat(w * s)); };
  const Eigen::Vector4d numeric = testing::NumericDerivative(jpl_at, t, h);
  const Eigen::Vector4d analytic = 0.5 * JplOmega(w) * jpl_at(t);
  EXPECT_LT((numeric - analytic).norm(), 1e-9);
  // The sign of [w x] matters: the other sign gives a clearly wrong derivative.
  Eigen::Matrix4d wrong = JplOmega(w);
  wrong.topLeftCorner<3, 3>() *= -1.0;
  EXPECT_GT((numeric - 0.5 * wrong * jpl_at(t)).norm(), 1e-2);
}

}  // namespace
}  // namespace quat
}  // namespace tdvio

// Tests of tdvio::mrp against rotation matrices (Kelly & Sukhatme 2010, eq. 3-7, 11).
#include "math/mrp.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace mrp {
namespace {

Eigen::Vector3d RandomRotVec(sim::SimRng* rng, double max_angle) {
  const Eigen::Vector3d u = testing::RandomUnitVector(rng);
  return u * rng->Uniform(0.0, max_angle);
}

TEST(Mrp, Eq4TanQuarterAngle) {
  const Eigen::Vector3d u = Eigen::Vector3d(1, -2, 3).normalized();
  for (double theta : {0.0, 1e-8, 0.3, 1.5, 3.0, kPi}) {
    const Eigen::Vector3d rho = FromRotationMatrix(so3::Exp(theta * u));
    const Eigen::Vector3d expected = std::tan(theta / 4.0) * u;
    // At theta = pi the rotation about u and about -u coincide: rho = u and its shadow -u
    // (|rho| = 1) are both right, and rounding (e.g. FMA in an AVX2 build) picks either.
    const double err = theta == kPi ? std::min((rho - expected).norm(), (rho + expected).norm())
                                     : (rho - expected).norm();
    EXPECT_LT(err, 1e-8) << theta;
    EXPECT_LE(rho.norm(), 1.0 + 1e-12);
  }
  // Eq. 5: small angles linearise as u theta / 4.
  EXPECT_LT((FromRotationMatrix(so3::Exp(1e-5 * u)) - 0.25e-5 * u).norm(), 1e-16);
}

TEST(Mrp, ConversionsRoundTrip) {
  sim::SimRng rng = testing::TestRng(21);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d phi = RandomRotVec(&rng, kPi);
    const Eigen::Matrix3d R = so3::Exp(phi);
    const Eigen::Quaterniond q = so3::ExpQuat(phi);
    const Eigen::Vector3d rho = FromQuaternion(q);
    EXPECT_LT((ToRotationMatrix(rho) - R).norm(), 1e-13);
    EXPECT_LT((ToQuaternion(rho).toRotationMatrix() - R).norm(), 1e-13);
    EXPECT_NEAR(ToQuaternion(rho).norm(), 1.0, 1e-15);
    EXPECT_LT((FromRotationMatrix(R) - rho).norm(), 1e-12);
    // -q is the same rotation and gives the same (canonical) MRP.
    Eigen::Quaterniond mq(-q.w(), -q.x(), -q.y(), -q.z());
    EXPECT_LT((FromQuaternion(mq) - rho).norm(), 1e-14);
  }
}

TEST(Mrp, ShadowSetIsSameRotation) {
  sim::SimRng rng = testing::TestRng(22);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d rho = FromRotationMatrix(so3::Exp(RandomRotVec(&rng, kPi)));
    if (rho.norm() < 1e-3) continue;
    const Eigen::Vector3d s = Shadow(rho);
    EXPECT_NEAR(s.norm() * rho.norm(), 1.0, 1e-12);
    EXPECT_LT((ToRotationMatrix(s) - ToRotationMatrix(rho)).norm(), 1e-12);
    EXPECT_LT((Canonical(s) - rho).norm(), 1e-12);
    EXPECT_LT((Canonical(rho) - rho).norm(), 0.0 + 1e-300);
    // Its quaternion is the negated one.
    EXPECT_LT((ToQuaternion(s).coeffs() + ToQuaternion(rho).coeffs()).norm(), 1e-12);
  }
  EXPECT_TRUE(std::isinf(Shadow(Eigen::Vector3d::Zero()).x()));
}

TEST(Mrp, InverseEq7) {
  sim::SimRng rng = testing::TestRng(23);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d rho = FromRotationMatrix(so3::Exp(RandomRotVec(&rng, kPi)));
    EXPECT_LT((ToRotationMatrix(rho).transpose() - ToRotationMatrix(Inverse(rho))).norm(), 1e-14);
  }
}

TEST(Mrp, CompositionEq6MatchesRotationMatrices) {
  sim::SimRng rng = testing::TestRng(24);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3d A = so3::Exp(RandomRotVec(&rng, kPi));
    const Eigen::Matrix3d B = so3::Exp(RandomRotVec(&rng, kPi));
    const Eigen::Vector3d rho = FromRotationMatrix(A), zeta = FromRotationMatrix(B);
    const Eigen::Vector3d c = Compose(rho, zeta);
    EXPECT_LT((ToRotationMatrix(c) - A * B).norm(), 1e-11);
    EXPECT_LE(c.norm(), 1.0 + 1e-12);
    // Also with non-canonical (shadow) inputs.
    if (zeta.norm() > 1e-3) {
      EXPECT_LT((ToRotationMatrix(Compose(rho, Shadow(zeta))) - A * B).norm(), 1e-10);
    }
  }
  // The order matters: rho . zeta is "zeta first, then rho".
  const Eigen::Vector3d rx = FromRotationMatrix(so3::Exp(Eigen::Vector3d(1.0, 0, 0)));
  const Eigen::Vector3d rz = FromRotationMatrix(so3::Exp(Eigen::Vector3d(0, 0, 1.0)));
  EXPECT_GT((ToRotationMatrix(Compose(rx, rz)) - ToRotationMatrix(Compose(rz, rx))).norm(), 0.1);
  // Singular denominator: rho = zeta on the unit sphere (two rotations by pi about u).
  const Eigen::Vector3d u = Eigen::Vector3d(0.2, 0.3, -0.9).normalized();
  const Eigen::Vector3d c = Compose(u, u);
  EXPECT_TRUE(c.allFinite());
  EXPECT_LT((ToRotationMatrix(c) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // Inverse composes to the identity.
  EXPECT_LT(Compose(rx, Inverse(rx)).norm(), 1e-15);
}

TEST(Mrp, KinematicsEq11MatchesNumericalDerivative) {
  // Trajectory R(t) = R0 Exp(a t + b t^2 / 2) has a known body rate only for a fixed axis,
  // so integrate R' = R [w(t) x] finely instead, with w(t) time-varying, and differentiate
  // the MRP trajectory numerically.
  auto w_of = [](double t) {
    return Eigen::Vector3d(1.2 * std::sin(2 * t), -0.8 + 0.5 * t, 2.0 * std::cos(t));
  };
  const Eigen::Matrix3d R0 = so3::Exp(Eigen::Vector3d(0.3, 0.2, -0.5));
  // Analytical R(t) for a check point: integrate with tiny steps and sample at t and t +- h.
  const double h = 1e-4, dt = 1e-6;
  Eigen::Matrix3d R = R0;
  double t = 0.0;
  std::vector<Eigen::Matrix3d> samples;
  std::vector<double> times = {0.7 - h, 0.7, 0.7 + h, 1.9 - h, 1.9, 1.9 + h};
  size_t k = 0;
  while (k < times.size()) {
    if (t >= times[k] - 0.5 * dt) {
      samples.push_back(R);
      ++k;
      continue;
    }
    // Midpoint rotation step (2nd order) is plenty with dt = 1e-6.
    R = R * so3::Exp(w_of(t + 0.5 * dt) * dt);
    t += dt;
  }
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector3d rm = FromRotationMatrix(samples[3 * c]);
    const Eigen::Vector3d r0 = FromRotationMatrix(samples[3 * c + 1]);
    const Eigen::Vector3d rp = FromRotationMatrix(samples[3 * c + 2]);
    const Eigen::Vector3d numeric = (rp - rm) / (2 * h);
    const Eigen::Vector3d analytic = Rate(r0, w_of(times[3 * c + 1]));
    EXPECT_LT((numeric - analytic).norm(), 1e-6) << numeric.transpose() << " vs " << analytic.transpose();
    // Expressing w in the fixed frame instead (w_G = R w) would be wrong: the test can fail.
    const Eigen::Vector3d wrong = Rate(r0, samples[3 * c + 1] * w_of(times[3 * c + 1]));
    EXPECT_GT((numeric - wrong).norm(), 1e-2);
  }
}

TEST(Mrp, KinematicsIntegrationWithShadowSwitch) {
  // Constant body rate about u: integrate eq. 11 by RK4, switching to the shadow set when
  // |rho| > 1; after 1.5 turns the MRP must match Exp(w t).
  const Eigen::Vector3d w = 2.0 * Eigen::Vector3d(0.6, -0.0, 0.8);
  Eigen::Vector3d rho = Eigen::Vector3d::Zero();
  const double dt = 1e-3;
  const int steps = static_cast<int>(std::round(1.5 * 2 * kPi / w.norm() / dt));
  int switches = 0;
  for (int i = 0; i < steps; ++i) {
    const Eigen::Vector3d k1 = Rate(rho, w);
    const Eigen::Vector3d k2 = Rate(rho + 0.5 * dt * k1, w);
    const Eigen::Vector3d k3 = Rate(rho + 0.5 * dt * k2, w);
    const Eigen::Vector3d k4 = Rate(rho + dt * k3, w);
    rho += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    if (rho.squaredNorm() > 1.0) {
      rho = Shadow(rho);
      ++switches;
    }
    EXPECT_LE(rho.norm(), 1.0 + 1e-12);
  }
  EXPECT_GE(switches, 1);
  EXPECT_LT((ToRotationMatrix(rho) - so3::Exp(w * steps * dt)).norm(), 1e-9);
}

}  // namespace
}  // namespace mrp
}  // namespace tdvio

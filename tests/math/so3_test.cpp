// Property and Jacobian tests of tdvio::so3 (docs/math/so3.md).
#include "math/so3.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace so3 {
namespace {

Eigen::Vector3d RandomUnit(sim::SimRng* rng) { return testing::RandomUnitVector(rng); }

// Angles covering the singular cases: 0, ~1e-9, the Taylor switch, generic, pi - 1e-7, pi.
std::vector<double> TestAngles() {
  return {0.0, 1e-12, 1e-9, 1e-7, 9.99e-7, 1.001e-6, 1e-4, 1e-3, 0.1, 0.5, 1.0, 2.0,
          3.0, kPi - 1e-3, kPi - 1e-5, kPi - 1e-7, kPi};
}

// Rotation about a unit axis by angle, built independently of Exp (Eigen's AngleAxis).
Eigen::Matrix3d AngleAxisMatrix(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

double RotationDistance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

TEST(So3, SkewIsCrossProduct) {
  sim::SimRng rng = testing::TestRng(1);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d a = 3.0 * RandomUnit(&rng), b = 2.0 * RandomUnit(&rng);
    EXPECT_LT((Skew(a) * b - a.cross(b)).norm(), 1e-14);
    EXPECT_LT((Skew(a) + Skew(a).transpose()).norm(), 1e-15);
  }
}

TEST(So3, ExpMatchesAngleAxisAndIsOrthonormal) {
  sim::SimRng rng = testing::TestRng(2);
  for (double theta : TestAngles()) {
    for (int i = 0; i < 10; ++i) {
      const Eigen::Vector3d u = RandomUnit(&rng);
      const Eigen::Matrix3d R = Exp(theta * u);
      EXPECT_LT((R - AngleAxisMatrix(theta, u)).norm(), 1e-14) << "theta=" << theta;
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-14);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    }
  }
}

TEST(So3, ExpQuatMatchesExp) {
  sim::SimRng rng = testing::TestRng(3);
  for (double theta : TestAngles()) {
    for (int i = 0; i < 10; ++i) {
      const Eigen::Vector3d phi = theta * RandomUnit(&rng);
      const Eigen::Quaterniond q = ExpQuat(phi);
      EXPECT_NEAR(q.norm(), 1.0, 1e-15);
      EXPECT_LT((q.toRotationMatrix() - Exp(phi)).norm(), 1e-14) << "theta=" << theta;
      // Hamilton: q = [cos(theta/2), sin(theta/2) u], w >= 0 for theta <= pi.
      EXPECT_NEAR(q.w(), std::cos(0.5 * theta), 1e-15);
    }
  }
}

TEST(So3, LogOfExpRoundTrip) {
  sim::SimRng rng = testing::TestRng(4);
  for (double theta : TestAngles()) {
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d u = RandomUnit(&rng);
      const Eigen::Vector3d phi = theta * u;
      const Eigen::Vector3d back = Log(Exp(phi));
      const Eigen::Vector3d back_q = LogQuat(ExpQuat(phi));
      if (theta < kPi - 1e-6) {
        // Away from pi the vector itself is recovered; relative accuracy near zero.
        const double tol = std::max(1e-15, 1e-9 * theta);
        EXPECT_LT((back - phi).norm(), std::max(tol, 2e-15)) << "theta=" << theta;
        EXPECT_LT((back_q - phi).norm(), std::max(tol, 2e-15)) << "theta=" << theta;
      } else if (theta < kPi) {
        // Just below pi the vector is still unique and recovered to full precision
        // (Eigen's matrix->quaternion takes the largest-diagonal branch there).
        EXPECT_LT((back - phi).norm(), 1e-13) << "theta=" << theta;
        EXPECT_LT((back_q - phi).norm(), 1e-13) << "theta=" << theta;
      } else {
        // Exactly pi: phi and -phi are the same rotation; either may come back.
        EXPECT_NEAR(back.norm(), kPi, 1e-13);
        EXPECT_LT(std::min((back - phi).norm(), (back + phi).norm()), 1e-13);
        EXPECT_LT(RotationDistance(Exp(back), Exp(phi)), 1e-13);
        EXPECT_LT(std::min((back_q - phi).norm(), (back_q + phi).norm()), 1e-13);
      }
      EXPECT_LE(back.norm(), kPi + 1e-12);
    }
  }
}

TEST(So3, ExpOfLogRoundTripOnRandomRotations) {
  sim::SimRng rng = testing::TestRng(5);
  for (int i = 0; i < 500; ++i) {
    const double angle = rng.Uniform(0.0, kPi);
    const Eigen::Matrix3d R = AngleAxisMatrix(angle, RandomUnit(&rng));
    EXPECT_LT((Exp(Log(R)) - R).norm(), 1e-13);
  }
  // Exactly pi about the coordinate axes and a diagonal (trace = -1).
  const std::vector<Eigen::Vector3d> axes = {
      Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(),
      Eigen::Vector3d(1, 1, 1).normalized(), Eigen::Vector3d(1, -2, 0.5).normalized()};
  for (const Eigen::Vector3d& u : axes) {
    const Eigen::Matrix3d R = AngleAxisMatrix(kPi, u);
    const Eigen::Vector3d phi = Log(R);
    EXPECT_NEAR(phi.norm(), kPi, 1e-13);
    EXPECT_LT((Exp(phi) - R).norm(), 1e-13);
  }
}

TEST(So3, LogQuatTakesShortestRotation) {
  // -q and q are the same rotation: Log must return |phi| <= pi for both.
  sim::SimRng rng = testing::TestRng(6);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d phi = 2.5 * RandomUnit(&rng);
    Eigen::Quaterniond q = ExpQuat(phi);
    Eigen::Quaterniond mq(-q.w(), -q.x(), -q.y(), -q.z());
    EXPECT_LT((LogQuat(mq) - phi).norm(), 1e-13);
    // A non-unit quaternion is normalised first.
    Eigen::Quaterniond q2(q.coeffs() * 3.0);
    EXPECT_LT((LogQuat(q2) - phi).norm(), 1e-13);
  }
}

TEST(So3, CompositionMatchesRotationMatrices) {
  sim::SimRng rng = testing::TestRng(7);
  for (int i = 0; i < 200; ++i) {
    const double a = rng.Uniform(0.0, 3.0), b = rng.Uniform(0.0, 3.0);
    const Eigen::Vector3d ua = RandomUnit(&rng), ub = RandomUnit(&rng);
    const Eigen::Matrix3d Ra = AngleAxisMatrix(a, ua), Rb = AngleAxisMatrix(b, ub);
    EXPECT_LT((Exp(a * ua) * Exp(b * ub) - Ra * Rb).norm(), 1e-13);
    EXPECT_LT(((ExpQuat(a * ua) * ExpQuat(b * ub)).toRotationMatrix() - Ra * Rb).norm(), 1e-13);
    // Log of the product is a rotation vector of the product.
    EXPECT_LT((Exp(Log(Ra * Rb)) - Ra * Rb).norm(), 1e-12);
    // Inverse: Exp(-phi) = Exp(phi)^T.
    EXPECT_LT((Exp(-a * ua) - Ra.transpose()).norm(), 1e-14);
  }
  // Same axis: angles add.
  const Eigen::Vector3d u = Eigen::Vector3d(0.3, -0.4, 0.5).normalized();
  EXPECT_LT((Log(Exp(0.7 * u) * Exp(1.1 * u)) - 1.8 * u).norm(), 1e-14);
  // Adjoint: R Exp(phi) R^T = Exp(R phi).
  const Eigen::Matrix3d R = Exp(Eigen::Vector3d(0.2, 1.0, -0.3));
  const Eigen::Vector3d phi(0.5, -0.1, 0.9);
  EXPECT_LT((R * Exp(phi) * R.transpose() - Exp(R * phi)).norm(), 1e-14);
}

// ---- Jacobians by central differences --------------------------------------------------

// Numerical right Jacobian: d/dphi Log(Exp(phi)^T Exp(phi)), central.
Eigen::Matrix3d NumericRightJacobian(const Eigen::Vector3d& phi, double h) {
  const Eigen::Matrix3d Rt = Exp(phi).transpose();
  return testing::NumericJacobian([&](const Eigen::Vector3d& p) { return Log(Rt * Exp(p)); }, phi, h);
}

// Numerical left Jacobian: d/dphi Log(Exp(phi) Exp(phi)^T), central.
Eigen::Matrix3d NumericLeftJacobian(const Eigen::Vector3d& phi, double h) {
  const Eigen::Matrix3d Rt = Exp(phi).transpose();
  return testing::NumericJacobian([&](const Eigen::Vector3d& p) { return Log(Exp(p) * Rt); }, phi, h);
}

// Numerical right-Jacobian inverse: d Log(Exp(phi) Exp(d)) / dd at d = 0.
Eigen::Matrix3d NumericRightJacobianInverse(const Eigen::Vector3d& phi, double h) {
  const Eigen::Matrix3d R = Exp(phi);
  return testing::NumericJacobian([&](const Eigen::Vector3d& d) { return Log(R * Exp(d)); },
                                  Eigen::Vector3d::Zero(), h);
}

// Numerical left-Jacobian inverse: d Log(Exp(d) Exp(phi)) / dd at d = 0.
Eigen::Matrix3d NumericLeftJacobianInverse(const Eigen::Vector3d& phi, double h) {
  const Eigen::Matrix3d R = Exp(phi);
  return testing::NumericJacobian([&](const Eigen::Vector3d& d) { return Log(Exp(d) * R); },
                                  Eigen::Vector3d::Zero(), h);
}

std::vector<Eigen::Vector3d> JacobianTestPoints() {
  sim::SimRng rng = testing::TestRng(8);
  std::vector<Eigen::Vector3d> pts;
  // Includes both sides of the 1e-4 Taylor switch, but stays below pi - 0.1 where the
  // inverse Jacobians blow up (Log is discontinuous at pi).
  for (double theta : {0.0, 1e-9, 5e-5, 9.9e-5, 1.01e-4, 1e-3, 0.1, 0.7, 1.5, 2.5, 3.0}) {
    for (int i = 0; i < 5; ++i) pts.push_back(theta * RandomUnit(&rng));
  }
  return pts;
}

TEST(So3Jacobians, RightJacobianMatchesCentralDifferences) {
  for (const auto& phi : JacobianTestPoints()) {
    const Eigen::Matrix3d num = NumericRightJacobian(phi, 1e-6);
    EXPECT_LT((RightJacobian(phi) - num).norm(), 1e-8) << phi.transpose()
        << " " << testing::CompareJacobians(RightJacobian(phi), num);
  }
}

TEST(So3Jacobians, LeftJacobianMatchesCentralDifferences) {
  for (const auto& phi : JacobianTestPoints()) {
    const Eigen::Matrix3d num = NumericLeftJacobian(phi, 1e-6);
    EXPECT_LT((LeftJacobian(phi) - num).norm(), 1e-8) << phi.transpose()
        << " " << testing::CompareJacobians(LeftJacobian(phi), num);
  }
}

TEST(So3Jacobians, RightJacobianInverseMatchesCentralDifferences) {
  for (const auto& phi : JacobianTestPoints()) {
    const Eigen::Matrix3d num = NumericRightJacobianInverse(phi, 1e-6);
    EXPECT_LT((RightJacobianInverse(phi) - num).norm(), 1e-7) << phi.transpose()
        << " " << testing::CompareJacobians(RightJacobianInverse(phi), num);
    EXPECT_LT((RightJacobianInverse(phi) * RightJacobian(phi) - Eigen::Matrix3d::Identity()).norm(),
              1e-12);
  }
}

TEST(So3Jacobians, LeftJacobianInverseMatchesCentralDifferences) {
  for (const auto& phi : JacobianTestPoints()) {
    const Eigen::Matrix3d num = NumericLeftJacobianInverse(phi, 1e-6);
    EXPECT_LT((LeftJacobianInverse(phi) - num).norm(), 1e-7) << phi.transpose()
        << " " << testing::CompareJacobians(LeftJacobianInverse(phi), num);
    EXPECT_LT((LeftJacobianInverse(phi) * LeftJacobian(phi) - Eigen::Matrix3d::Identity()).norm(),
              1e-12);
  }
}

TEST(So3Jacobians, LeftRightRelations) {
  // Jl(phi) = Exp(phi) Jr(phi) and Jl(phi) = Jr(-phi).
  for (const auto& phi : JacobianTestPoints()) {
    EXPECT_LT((LeftJacobian(phi) - Exp(phi) * RightJacobian(phi)).norm(), 1e-13);
    EXPECT_LT((LeftJacobian(phi) - RightJacobian(-phi)).norm(), 1e-15);
  }
}

TEST(So3Jacobians, FirstOrderPropertyOfExp) {
  // Exp(phi + d) ~= Exp(phi) Exp(Jr d): the error is second order in |d|.
  const Eigen::Vector3d phi(0.4, -1.2, 0.8);
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  double prev = 0.0;
  for (double s : {1e-2, 1e-3}) {
    const Eigen::Vector3d d = s * dir;
    const double err =
        Log((Exp(phi) * Exp(RightJacobian(phi) * d)).transpose() * Exp(phi + d)).norm();
    if (prev > 0.0) EXPECT_LT(err, prev * 0.02);  // ~100x smaller for 10x smaller step
    prev = err;
  }
}

TEST(So3, OrthonormalizeProjectsOntoSo3) {
  sim::SimRng rng = testing::TestRng(9);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Matrix3d R = Exp(2.0 * RandomUnit(&rng));
    Eigen::Matrix3d noisy = R;
    for (int k = 0; k < 9; ++k) noisy.data()[k] += 1e-3 * rng.Normal();
    const Eigen::Matrix3d P = Orthonormalize(noisy);
    EXPECT_LT((P.transpose() * P - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(P.determinant(), 1.0, 1e-14);
    EXPECT_LT((P - R).norm(), 1e-2);
    EXPECT_LT((Orthonormalize(R) - R).norm(), 1e-14);
  }
  // A reflection is mapped to a proper rotation.
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  F(2, 2) = -1.0;
  EXPECT_NEAR(Orthonormalize(F).determinant(), 1.0, 1e-14);
}

}  // namespace
}  // namespace so3
}  // namespace tdvio

// The test helpers themselves: numeric Jacobians are right, and the comparison fails when an
// analytic Jacobian is wrong (a Jacobian test that cannot fail is a defect).
#include "test_support/numeric_diff.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "math/so3.h"

namespace tdvio {
namespace {

TEST(NumericDiff, JacobianOfASmoothMap) {
  // f(x) = (x0 x1, sin x2, x0^2 + x2), J = [x1 x0 0; 0 0 cos x2; 2 x0 0 1].
  auto f = [](const Eigen::Vector3d& x) {
    return Eigen::Vector3d(x(0) * x(1), std::sin(x(2)), x(0) * x(0) + x(2));
  };
  const Eigen::Vector3d x(0.3, -1.2, 0.7);
  Eigen::Matrix3d J;
  J << x(1), x(0), 0, 0, 0, std::cos(x(2)), 2 * x(0), 0, 1;
  const Eigen::MatrixXd num = testing::NumericJacobian(f, x, 1e-6);
  ASSERT_EQ(num.rows(), 3);
  ASSERT_EQ(num.cols(), 3);
  EXPECT_LT((num - J).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_TRUE(testing::JacobianNear(J, num, 1e-9, 0.0));
  // Scalar argument.
  const Eigen::VectorXd d = testing::NumericDerivative(
      [](double t) { return Eigen::Vector2d(t * t, std::exp(t)); }, 0.5, 1e-5);
  EXPECT_NEAR(d(0), 1.0, 1e-9);
  EXPECT_NEAR(d(1), std::exp(0.5), 1e-9);
}

TEST(NumericDiff, BoxPlusOnARotation) {
  // d(R p)/dθ for the left perturbation R ⊞ θ = Exp(θ) R is -[R p]x.
  const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(0.4, -0.9, 1.3));
  const Eigen::Vector3d p(1.0, 2.0, -0.5);
  const Eigen::MatrixXd num = testing::NumericJacobian(
      [&](const Eigen::Matrix3d& Rx) { return Eigen::Vector3d(Rx * p); }, R, 3,
      [](const Eigen::Matrix3d& Rx, const Eigen::VectorXd& d) {
        return Eigen::Matrix3d(so3::Exp(Eigen::Vector3d(d)) * Rx);
      },
      1e-6);
  const Eigen::Matrix3d J = -so3::Skew(R * p);
  EXPECT_TRUE(testing::JacobianNear(J, num, 1e-9, 0.0));
  // The right perturbation has another Jacobian: the comparison must tell them apart.
  EXPECT_FALSE(testing::JacobianNear(Eigen::Matrix3d(-R * so3::Skew(p)), num, 1e-6, 1e-4));
}

TEST(NumericDiff, ComparisonFailsAndNamesTheWorstEntry) {
  Eigen::Matrix<double, 2, 3> N;
  N << 1.0, -2.0, 3.0, 0.5, 0.0, 100.0;
  Eigen::Matrix<double, 2, 3> A = N;
  EXPECT_TRUE(testing::JacobianNear(A, N, 0.0, 0.0));
  A(1, 1) = 2e-6;  // absolute 2e-6 where N is 0
  const ::testing::AssertionResult r = testing::JacobianNear(A, N, 1e-6, 1e-4);
  EXPECT_FALSE(r);
  EXPECT_NE(std::string(r.message()).find("entry (1, 1)"), std::string::npos) << r.message();
  const testing::JacobianDiff d = testing::CompareJacobians(A, N);
  EXPECT_EQ(d.abs_row, 1);
  EXPECT_EQ(d.abs_col, 1);
  EXPECT_DOUBLE_EQ(d.max_abs, 2e-6);
  // The relative tolerance scales with |N|: 1e-3 on the entry 100 passes at rel 1e-4 ...
  A = N;
  A(1, 2) += 5e-3;
  EXPECT_TRUE(testing::JacobianNear(A, N, 1e-6, 1e-4));
  // ... but not at rel 1e-5.
  EXPECT_FALSE(testing::JacobianNear(A, N, 1e-6, 1e-5));
  // NaN, infinity and a size mismatch never pass.
  A = N;
  A(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(testing::JacobianNear(A, N, 1e300, 1e300));
  EXPECT_FALSE(testing::CompareJacobians(A, N).finite);
  A(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(testing::JacobianNear(A, N, 1e300, 1e300));
  EXPECT_FALSE(testing::JacobianNear(Eigen::Matrix2d::Zero(), N, 1e300, 1e300));
}

}  // namespace
}  // namespace tdvio

#include "tdvio/eval/metrics.h"

#include <cmath>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace eval {
namespace {

TEST(Metrics, RmseKnownValues) {
  EXPECT_DOUBLE_EQ(Rmse(std::vector<double>{3.0, -4.0}), std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(Rmse(std::vector<double>{2.0}), 2.0);
  const std::vector<Eigen::Vector3d> v = {Eigen::Vector3d(3, 4, 0), Eigen::Vector3d(0, 0, 0)};
  EXPECT_DOUBLE_EQ(Rmse(v), std::sqrt(12.5));
  std::vector<Eigen::VectorXd> vx = {Eigen::Vector2d(1, 2), Eigen::Vector2d(-3, 2)};
  const Eigen::VectorXd per = RmsePerComponent(vx);
  EXPECT_DOUBLE_EQ(per(0), std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(per(1), 2.0);
}

TEST(Metrics, RmseRejectsBadInput) {
  EXPECT_THROW(Rmse(std::vector<double>{}), InputError);
  EXPECT_THROW(Rmse(std::vector<double>{1.0, NAN}), InputError);
  std::vector<Eigen::VectorXd> mixed = {Eigen::Vector2d(1, 2), Eigen::Vector3d(1, 2, 3)};
  EXPECT_THROW(Rmse(mixed), InputError);
}

TEST(Metrics, NeesKnownValue) {
  Eigen::Matrix3d P = Eigen::Vector3d(4.0, 1.0, 0.25).asDiagonal();
  EXPECT_NEAR(Nees(Eigen::Vector3d(2.0, 1.0, 0.5), P), 3.0, 1e-14);
  // Correlated covariance: compare to the explicit inverse.
  Eigen::Matrix2d C;
  C << 2.0, 0.9, 0.9, 1.0;
  const Eigen::Vector2d e(0.3, -1.2);
  EXPECT_NEAR(Nees(e, C), e.dot(C.inverse() * e), 1e-13);
}

TEST(Metrics, NeesAveragesToDimensionForConsistentErrors) {
  sim::SimRng rng = testing::TestRng(41);
  Eigen::Matrix3d A;
  A << 1.0, 0.0, 0.0, 0.5, 2.0, 0.0, -0.3, 0.4, 0.7;
  const Eigen::Matrix3d P = A * A.transpose();
  double sum = 0.0;
  const int N = 20000;
  for (int i = 0; i < N; ++i) sum += Nees(A * rng.Normal3(), P);
  EXPECT_NEAR(sum / N, 3.0, 0.1);
}

TEST(Metrics, NeesFailsClearlyOnBadCovariance) {
  Eigen::Matrix2d notpd;
  notpd << 1.0, 2.0, 2.0, 1.0;  // eigenvalues 3, -1
  try {
    Nees(Eigen::Vector2d(1, 1), notpd);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
  Eigen::Matrix2d singular = Eigen::Matrix2d::Zero();
  singular(0, 0) = 1.0;
  EXPECT_THROW(Nees(Eigen::Vector2d(1, 1), singular), InputError);
  Eigen::Matrix2d asym;
  asym << 1.0, 0.5, 0.0, 1.0;
  EXPECT_THROW(Nees(Eigen::Vector2d(1, 1), asym), InputError);
  EXPECT_THROW(Nees(Eigen::Vector3d(1, 1, 1), Eigen::Matrix2d::Identity()), InputError);
  double out = 0;
  std::string why;
  EXPECT_FALSE(TryNees(Eigen::Vector3d(1, 1, 1), Eigen::Matrix2d::Identity(), &out, &why));
  EXPECT_NE(why.find("2x2, expected 3x3"), std::string::npos) << why;
  EXPECT_TRUE(TryNees(Eigen::Vector2d(1, 1), Eigen::Matrix2d::Identity(), &out, &why));
  EXPECT_DOUBLE_EQ(out, 2.0);
}

}  // namespace
}  // namespace eval
}  // namespace tdvio

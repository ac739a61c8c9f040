#include "tdvio/eval/alignment.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace eval {
namespace {

std::vector<Eigen::Vector3d> RandomPoints(int n, unsigned seed) {
  sim::SimRng rng = testing::TestRng(seed);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d x;
    for (int k = 0; k < 3; ++k) x(k) = rng.Uniform(-5.0, 5.0);
    x.z() *= 0.3;
    p.push_back(x);
  }
  return p;
}

std::vector<Eigen::Vector3d> Transform(const std::vector<Eigen::Vector3d>& p, double s,
                                       const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& x : p) out.push_back(s * R * x + t);
  return out;
}

TEST(Alignment, Sim3RecoversKnownTransformExactly) {
  const auto pe = RandomPoints(50, 51);
  const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(0.4, -1.1, 2.3));
  const Eigen::Vector3d t(3.0, -2.0, 0.5);
  const double s = 1.7;
  const Alignment a = AlignPositions(pe, Transform(pe, s, R, t), AlignmentType::kSim3);
  EXPECT_NEAR(a.scale, s, 1e-12);
  EXPECT_LT((a.R - R).norm(), 1e-12);
  EXPECT_LT((a.t - t).norm(), 1e-11);
}

TEST(Alignment, Se3RecoversKnownTransformExactly) {
  const auto pe = RandomPoints(50, 52);
  const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(-2.0, 0.3, 0.9));
  const Eigen::Vector3d t(-1.0, 4.0, 2.0);
  const Alignment a = AlignPositions(pe, Transform(pe, 1.0, R, t), AlignmentType::kSe3);
  EXPECT_DOUBLE_EQ(a.scale, 1.0);
  EXPECT_LT((a.R - R).norm(), 1e-12);
  EXPECT_LT((a.t - t).norm(), 1e-11);
  // A planar point set (rank 2) still determines the rotation, without a reflection.
  std::vector<Eigen::Vector3d> planar = pe;
  for (auto& p : planar) p.z() = 0.0;
  const Alignment b = AlignPositions(planar, Transform(planar, 1.0, R, t), AlignmentType::kSe3);
  EXPECT_LT((b.R - R).norm(), 1e-11);
  EXPECT_NEAR(b.R.determinant(), 1.0, 1e-12);
}

TEST(Alignment, PosYawRecoversYawAndTranslation) {
  const auto pe = RandomPoints(30, 53);
  const double yaw = 2.8;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(10.0, -3.0, 1.5);
  const Alignment a = AlignPositions(pe, Transform(pe, 1.0, R, t), AlignmentType::kPosYaw);
  EXPECT_LT((a.R - R).norm(), 1e-12);
  EXPECT_LT((a.t - t).norm(), 1e-11);
  // With a roll in the true transform, 4-DOF cannot absorb it: R stays a pure yaw.
  const Eigen::Matrix3d Rr = R * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Alignment b = AlignPositions(pe, Transform(pe, 1.0, Rr, t), AlignmentType::kPosYaw);
  EXPECT_LT((b.R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 1e-14);
}

TEST(Alignment, NoisyPointsGiveCloseTransform) {
  const auto pe = RandomPoints(500, 54);
  const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(0.1, 0.2, 0.3));
  const Eigen::Vector3d t(1, 2, 3);
  auto pg = Transform(pe, 1.0, R, t);
  sim::SimRng rng = testing::TestRng(55);
  for (auto& p : pg) p += 0.01 * rng.Normal3();
  const Alignment a = AlignPositions(pe, pg, AlignmentType::kSe3);
  EXPECT_LT(so3::Log(a.R.transpose() * R).norm(), 2e-3);
  EXPECT_LT((a.t - t).norm(), 5e-3);
}

TEST(Alignment, DegenerateInputThrows) {
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 2.0 * i, 0.0);
  EXPECT_THROW(AlignPositions(line, line, AlignmentType::kSe3), InputError);
  EXPECT_THROW(AlignPositions(line, line, AlignmentType::kSim3), InputError);
  std::vector<Eigen::Vector3d> vertical;
  for (int i = 0; i < 10; ++i) vertical.emplace_back(1.0, 2.0, i);
  EXPECT_THROW(AlignPositions(vertical, vertical, AlignmentType::kPosYaw), InputError);
  EXPECT_THROW(AlignPositions(RandomPoints(2, 1), RandomPoints(2, 2), AlignmentType::kSe3), InputError);
  EXPECT_THROW(AlignPositions(RandomPoints(5, 1), RandomPoints(4, 2), AlignmentType::kPosYaw), InputError);
  // Identity alignment needs nothing.
  const Alignment a = AlignPositions({}, {}, AlignmentType::kNone);
  EXPECT_EQ(a.R, Eigen::Matrix3d::Identity());
}

TEST(Alignment, ParseNames) {
  AlignmentType t;
  for (auto type : {AlignmentType::kNone, AlignmentType::kSe3, AlignmentType::kSim3, AlignmentType::kPosYaw}) {
    ASSERT_TRUE(ParseAlignmentType(AlignmentTypeName(type), &t));
    EXPECT_EQ(t, type);
  }
  EXPECT_FALSE(ParseAlignmentType("yaw", &t));
}

}  // namespace
}  // namespace eval
}  // namespace tdvio

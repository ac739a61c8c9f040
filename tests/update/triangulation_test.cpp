// Triangulation: exact from noiseless views, within noise from noisy ones, and each failure
// reason on a case built to trigger it.
#include "update/triangulation.h"

#include <vector>

#include <gtest/gtest.h>

#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

struct Views {
  std::vector<Eigen::Isometry3d> T_G_C;
  std::vector<Eigen::Vector2d> xn;
};

// n cameras spread along a baseline of baseline_m in x, each looking roughly at +z with a
// small random rotation, observing p_G_f (noise sigma in normalised units).
Views MakeViews(const Eigen::Vector3d& p_G_f, int n, double baseline_m, double sigma,
                sim::SimRng* rng) {
  Views v;
  for (int k = 0; k < n; ++k) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = so3::Exp(0.1 * rng->Normal3());
    const double s = n > 1 ? static_cast<double>(k) / (n - 1) - 0.5 : 0.0;
    const Eigen::Vector2d yz = 0.1 * testing::NormalVector<2>(rng);
    T.translation() = Eigen::Vector3d(baseline_m * s, yz(0), yz(1));
    const Eigen::Vector3d p_C = T.inverse() * p_G_f;
    v.T_G_C.push_back(T);
    v.xn.push_back(p_C.head<2>() / p_C.z() + sigma * testing::NormalVector<2>(rng));
  }
  return v;
}

TEST(Triangulation, OptionsValidate) {
  TriangulationOptions o;
  EXPECT_EQ(o.validate(), "");
  o.min_depth_m = 0.0;
  EXPECT_NE(o.validate().find("min_depth_m"), std::string::npos);
  o = TriangulationOptions();
  o.max_iterations = 0;
  EXPECT_NE(o.validate().find("max_iterations"), std::string::npos);
  o = TriangulationOptions();
  o.min_observations = 1;
  EXPECT_NE(o.validate().find("min_observations"), std::string::npos);
}

TEST(Triangulation, ExactFromNoiselessViews) {
  sim::SimRng rng = testing::TestRng(42);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p(i) = rng.Uniform(-2.0, 2.0);
    p.z() = 3.0 + 2.0 * (p.z() + 2.0);
    const Views v = MakeViews(p, 2 + trial % 9, 1.0, 0.0, &rng);
    const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
    ASSERT_TRUE(res.ok()) << res.message;
    EXPECT_LT((res.p_G_f - p).norm(), 1e-9 * p.norm()) << "trial " << trial;
    EXPECT_LT(res.max_reprojection_error, 1e-10);
    EXPECT_GT(res.parallax_rad, 0.05);
  }
}

// Fisher information of the point (in G) from the views, at the true point: sum J^T J / s^2.
Eigen::Matrix3d PointInformation(const Views& v, const Eigen::Vector3d& p, double sigma) {
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  for (const auto& T : v.T_G_C) {
    const Eigen::Matrix3d R_C_G = T.linear().transpose();
    const Eigen::Vector3d pc = T.inverse() * p;
    Eigen::Matrix<double, 2, 3> dz_dpc;
    dz_dpc << 1 / pc.z(), 0, -pc.x() / (pc.z() * pc.z()), 0, 1 / pc.z(),
        -pc.y() / (pc.z() * pc.z());
    const Eigen::Matrix<double, 2, 3> J = dz_dpc * R_C_G;
    info += J.transpose() * J / (sigma * sigma);
  }
  return info;
}

TEST(Triangulation, WithinNoiseFromNoisyViews) {
  // 1 px at f = 460 px; 10 views over 1 m, point at ~5 m. The estimator is (nearly)
  // efficient: the NEES of the error against the Cramer-Rao bound averages ~3 (chi2, 3 dof),
  // and no trial exceeds the 99.99% quantile (21.1).
  sim::SimRng rng = testing::TestRng(7);
  const double sigma = 1.0 / 460.0;
  double nees_sum = 0.0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p(i) = rng.Uniform(-1.0, 1.0);
    p.z() += 5.0;
    const Views v = MakeViews(p, 10, 1.0, sigma, &rng);
    const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
    ASSERT_TRUE(res.ok()) << res.message;
    const Eigen::Vector3d e = res.p_G_f - p;
    const double nees = e.dot(PointInformation(v, p, sigma) * e);
    EXPECT_LT(nees, 21.1) << "trial " << trial << " error " << e.transpose();
    EXPECT_LT(e.norm(), 0.5) << "trial " << trial;
    nees_sum += nees;
    // The optimum's reprojection errors are of the size of the noise.
    EXPECT_LT(res.rms_reprojection_error, 4.0 * sigma);
  }
  const double mean_nees = nees_sum / trials;
  EXPECT_GT(mean_nees, 2.2);
  EXPECT_LT(mean_nees, 4.0);
}

TEST(Triangulation, ResultIsMinimumOfReprojectionError) {
  // At the optimum the reprojection gradient vanishes: perturbing the returned point in any
  // direction must not reduce the summed squared reprojection error.
  sim::SimRng rng = testing::TestRng(3);
  const Eigen::Vector3d p(0.3, -0.2, 4.0);
  const Views v = MakeViews(p, 8, 0.8, 1.0 / 460.0, &rng);
  const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
  ASSERT_TRUE(res.ok()) << res.message;
  auto cost = [&](const Eigen::Vector3d& q) {
    double c = 0;
    for (size_t k = 0; k < v.xn.size(); ++k) {
      const Eigen::Vector3d pc = v.T_G_C[k].inverse() * q;
      c += (pc.head<2>() / pc.z() - v.xn[k]).squaredNorm();
    }
    return c;
  };
  const double c0 = cost(res.p_G_f);
  for (int i = 0; i < 3; ++i) {
    for (double s : {-1e-3, 1e-3}) {
      Eigen::Vector3d q = res.p_G_f;
      q(i) += s;
      EXPECT_GE(cost(q), c0) << "axis " << i << " step " << s;
    }
  }
}

TEST(Triangulation, TooFewObservations) {
  sim::SimRng rng = testing::TestRng(1);
  Views v = MakeViews(Eigen::Vector3d(0, 0, 5), 1, 0.0, 0.0, &rng);
  TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
  EXPECT_EQ(res.status, TriangulationStatus::kTooFewObservations);
  EXPECT_FALSE(res.message.empty());
  v = MakeViews(Eigen::Vector3d(0, 0, 5), 3, 1.0, 0.0, &rng);
  v.xn.pop_back();
  res = TriangulatePoint(v.T_G_C, v.xn);
  EXPECT_EQ(res.status, TriangulationStatus::kTooFewObservations);
  TriangulationOptions o;
  o.min_observations = 4;
  v = MakeViews(Eigen::Vector3d(0, 0, 5), 3, 1.0, 0.0, &rng);
  EXPECT_EQ(TriangulatePoint(v.T_G_C, v.xn, o).status, TriangulationStatus::kTooFewObservations);
}

TEST(Triangulation, InvalidInput) {
  sim::SimRng rng = testing::TestRng(1);
  Views v = MakeViews(Eigen::Vector3d(0, 0, 5), 3, 1.0, 0.0, &rng);
  v.xn[1].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(TriangulatePoint(v.T_G_C, v.xn).status, TriangulationStatus::kInvalidInput);
}

TEST(Triangulation, PureRotationHasTooLittleParallax) {
  sim::SimRng rng = testing::TestRng(5);
  Views v = MakeViews(Eigen::Vector3d(0.5, 0.2, 5.0), 6, 0.0, 1.0 / 460.0, &rng);
  for (auto& T : v.T_G_C) T.translation().setZero();
  // Recompute the (noiseless) observations for zero translation.
  for (size_t k = 0; k < v.xn.size(); ++k) {
    const Eigen::Vector3d pc = v.T_G_C[k].inverse() * Eigen::Vector3d(0.5, 0.2, 5.0);
    v.xn[k] = pc.head<2>() / pc.z();
  }
  const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
  EXPECT_EQ(res.status, TriangulationStatus::kTooLittleParallax) << res.message;
}

TEST(Triangulation, TinyBaselineFarPointHasTooLittleParallax) {
  sim::SimRng rng = testing::TestRng(6);
  const Views v = MakeViews(Eigen::Vector3d(0.0, 0.0, 20.0), 5, 0.01, 0.0, &rng);
  // The 0.1 m random lateral offsets of MakeViews give ~0.2/20 rad; use a point far enough.
  const Views far = MakeViews(Eigen::Vector3d(0.0, 0.0, 300.0), 5, 0.01, 0.0, &rng);
  const TriangulationResult res = TriangulatePoint(far.T_G_C, far.xn);
  EXPECT_EQ(res.status, TriangulationStatus::kTooLittleParallax) << res.message;
  // The same geometry at 20 m passes with the default threshold relaxed to zero.
  TriangulationOptions o;
  o.min_parallax_rad = 0.0;
  EXPECT_TRUE(TriangulatePoint(v.T_G_C, v.xn, o).ok());
}

TEST(Triangulation, ParallelRaysHaveTooLittleParallax) {
  // Cameras translating along the ray to the point: all bearings identical.
  std::vector<Eigen::Isometry3d> T(3, Eigen::Isometry3d::Identity());
  std::vector<Eigen::Vector2d> xn(3, Eigen::Vector2d::Zero());
  for (int k = 0; k < 3; ++k) T[k].translation() = Eigen::Vector3d(0, 0, 0.5 * k);
  EXPECT_EQ(TriangulatePoint(T, xn).status, TriangulationStatus::kTooLittleParallax);
}

TEST(Triangulation, PointBehindCameras) {
  sim::SimRng rng = testing::TestRng(8);
  // Observations of a point behind the cameras: the rays (as lines) meet at z < 0.
  const Views v = MakeViews(Eigen::Vector3d(0.2, 0.1, -4.0), 5, 1.0, 0.0, &rng);
  const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
  EXPECT_EQ(res.status, TriangulationStatus::kBehindCamera) << res.message;
}

TEST(Triangulation, TooCloseIsBehindCamera) {
  sim::SimRng rng = testing::TestRng(9);
  const Views v = MakeViews(Eigen::Vector3d(0.0, 0.0, 1.0), 4, 0.5, 0.0, &rng);
  TriangulationOptions o;
  o.min_depth_m = 2.0;
  EXPECT_EQ(TriangulatePoint(v.T_G_C, v.xn, o).status, TriangulationStatus::kBehindCamera);
}

TEST(Triangulation, OutlierGivesLargeReprojectionError) {
  sim::SimRng rng = testing::TestRng(10);
  Views v = MakeViews(Eigen::Vector3d(0.3, 0.1, 5.0), 6, 1.0, 0.0, &rng);
  v.xn[3] += Eigen::Vector2d(0.08, -0.05);  // ~40 px at f = 460 px
  const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn);
  EXPECT_EQ(res.status, TriangulationStatus::kLargeReprojectionError) << res.message;
  EXPECT_GT(res.max_reprojection_error, 0.01);
}

TEST(Triangulation, IterationLimitGivesNotConverged) {
  sim::SimRng rng = testing::TestRng(11);
  const double sigma = 3.0 / 460.0;  // 3 px: the linear init is far from the optimum
  const Views v = MakeViews(Eigen::Vector3d(0.3, 0.1, 5.0), 6, 1.0, sigma, &rng);
  TriangulationOptions o;
  // The reprojection gate is not under test here: at the default (0.01, 4.6 px, 1.5 sigma of
  // this noise) the converged result passed it for 593 of 2000 seeds (the draw of the former
  // std::normal_distribution version was one of them). At 6 sigma a view's error exceeds it
  // with probability exp(-18) ~ 1.5e-8 (all 2000 seeds pass; the 1-iteration result is
  // kNotConverged for all of them).
  o.max_reprojection_error = 6.0 * sigma;
  o.max_iterations = 1;
  const TriangulationResult res = TriangulatePoint(v.T_G_C, v.xn, o);
  EXPECT_EQ(res.status, TriangulationStatus::kNotConverged) << res.message;
  o.max_iterations = 20;
  EXPECT_TRUE(TriangulatePoint(v.T_G_C, v.xn, o).ok());
}

TEST(Triangulation, StatusNames) {
  EXPECT_STREQ(TriangulationStatusName(TriangulationStatus::kOk), "ok");
  EXPECT_STREQ(TriangulationStatusName(TriangulationStatus::kTooLittleParallax),
               "too_little_parallax");
  EXPECT_STREQ(TriangulationStatusName(TriangulationStatus::kBehindCamera), "behind_camera");
}

}  // namespace
}  // namespace tdvio

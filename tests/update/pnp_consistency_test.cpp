// CheckPnpConsistency (update/pnp_consistency.h): gross outliers among the observations of a
// planar board and of a general 3D map are found from the frame's own geometry, good points
// are kept at about the false-alarm rate the quantile says (also with only 6 observations,
// where a pose fitted to 5 is weak), and it abstains when it cannot decide.
#include "update/pnp_consistency.h"


#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

constexpr double kFocalPx = 450.0;

struct Frame {
  std::vector<Eigen::Vector3d> p_M;
  std::vector<Eigen::Vector2d> xn;
  std::vector<bool> outlier;
};

// A camera 1.5-3 m in front of the points, looking at them, with pixel noise sigma_px and
// a fraction of outliers moved by 20-60 px.
Frame MakeFrame(sim::SimRng* rng, bool planar, int n, double sigma_px, double outlier_fraction) {
  auto u = [rng]() { return rng->Uniform(-1.0, 1.0); };
  // Drawn in order: a vector's coordinates x, y, z.
  auto u3 = [&u](double sx, double sy, double sz) {
    Eigen::Vector3d v;
    v.x() = sx * u();
    v.y() = sy * u();
    v.z() = sz * u();
    return v;
  };
  const double angle = 0.4 * u();
  const Eigen::Matrix3d R_C_M =
      Eigen::AngleAxisd(angle, u3(1.0, 1.0, 1.0).normalized()).toRotationMatrix();
  const Eigen::Vector3d t_C_M = Eigen::Vector3d(0.0, 0.0, 2.25) + u3(0.2, 0.2, 0.75);
  Frame f;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p = u3(0.5, 0.4, 0.5);
    if (planar) p.z() = 0.0;
    const Eigen::Vector3d c = R_C_M * p + t_C_M;
    Eigen::Vector2d x =
        c.head<2>() / c.z() + sigma_px / kFocalPx * testing::NormalVector<2>(rng);
    const bool bad = (i + 0.5) / n < outlier_fraction;  // the first ones
    if (bad) {
      const double a = kPi * u(), d = (40.0 + 20.0 * u()) / kFocalPx;
      x += d * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    f.p_M.push_back(p);
    f.xn.push_back(x);
    f.outlier.push_back(bad);
  }
  return f;
}

struct Tally {
  int outliers = 0, outliers_found = 0, good = 0, good_rejected = 0, unchecked = 0;
};

Tally RunTrials(bool planar, int n, double outlier_fraction, int trials) {
  sim::SimRng rng = testing::TestRng(planar ? 11 : 12);
  const PnpConsistencyOptions o;
  Tally t;
  for (int k = 0; k < trials; ++k) {
    const Frame f = MakeFrame(&rng, planar, n, 1.0, outlier_fraction);
    const PnpConsistencyResult r = CheckPnpConsistency(f.p_M, f.xn, kFocalPx, 1.0, o);
    EXPECT_EQ(r.inlier.size(), f.p_M.size());
    if (!r.checked) ++t.unchecked;
    int counted = 0;
    for (size_t i = 0; i < f.p_M.size(); ++i) {
      counted += r.inlier[i] ? 0 : 1;
      if (f.outlier[i]) {
        ++t.outliers;
        t.outliers_found += r.inlier[i] ? 0 : 1;
      } else {
        ++t.good;
        t.good_rejected += r.inlier[i] ? 0 : 1;
      }
    }
    EXPECT_EQ(counted, r.outliers);
  }
  return t;
}

TEST(PnpConsistency, FindsGrossOutliersOnABoard) {
  const Tally t = RunTrials(true, 36, 0.1, 200);
  EXPECT_EQ(t.unchecked, 0);
  EXPECT_EQ(t.outliers_found, t.outliers);
  EXPECT_LE(t.good_rejected, 0.005 * t.good) << t.good_rejected << " of " << t.good;
}

TEST(PnpConsistency, FindsGrossOutliersInA3dMap) {
  const Tally t = RunTrials(false, 20, 0.15, 200);
  EXPECT_EQ(t.unchecked, 0);
  EXPECT_EQ(t.outliers_found, t.outliers);
  EXPECT_LE(t.good_rejected, 0.005 * t.good) << t.good_rejected << " of " << t.good;
}

// Six observations: one redundant point over the minimal 4 + pose; the prediction
// covariance keeps the good ones (a fixed 3.7-sigma radius rejected ~4% of the good
// observations of the 6-11 per frame of lm-map).
TEST(PnpConsistency, FewObservationsKeepTheGoodOnes) {
  const Tally clean = RunTrials(false, 6, 0.0, 400);
  EXPECT_LE(clean.good_rejected, 0.01 * clean.good) << clean.good_rejected << " of " << clean.good;
  const Tally one_bad = RunTrials(false, 6, 1.0 / 6.0, 400);
  EXPECT_GE(one_bad.outliers_found, 0.9 * one_bad.outliers)
      << one_bad.outliers_found << " of " << one_bad.outliers;
}

TEST(PnpConsistency, AbstainsWhenItCannotDecide) {
  sim::SimRng rng = testing::TestRng(3);
  PnpConsistencyOptions o;
  // Too few observations.
  Frame f = MakeFrame(&rng, true, 5, 1.0, 0.2);
  PnpConsistencyResult r = CheckPnpConsistency(f.p_M, f.xn, kFocalPx, 1.0, o);
  EXPECT_FALSE(r.checked);
  EXPECT_EQ(r.outliers, 0);
  for (bool in : r.inlier) EXPECT_TRUE(in);
  // Most observations wrong: no pose explains half of them.
  f = MakeFrame(&rng, false, 20, 1.0, 0.7);
  r = CheckPnpConsistency(f.p_M, f.xn, kFocalPx, 1.0, o);
  EXPECT_FALSE(r.checked);
  EXPECT_EQ(r.outliers, 0);
  // Mismatched inputs and bad options.
  f.xn.pop_back();
  EXPECT_THROW(CheckPnpConsistency(f.p_M, f.xn, kFocalPx, 1.0, o), InputError);
  f.xn.push_back(f.xn.back());
  EXPECT_THROW(CheckPnpConsistency(f.p_M, f.xn, kFocalPx, 0.0, o), InputError);
  o.min_observations = 3;
  EXPECT_NE(o.validate(), "");
  o = PnpConsistencyOptions{};
  EXPECT_EQ(o.validate(), "");
  o.probability = 1.0;
  EXPECT_NE(o.validate(), "");
}

}  // namespace
}  // namespace tdvio

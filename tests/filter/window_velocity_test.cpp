// The first window's velocity error from its bearings (filter/window_velocity.h): recovered
// from a simulated window whose clones carry a position and a velocity error, exactly without
// pixel noise and to a few cm/s with it; refused without parallax.
#include "filter/window_velocity.h"

#include <cmath>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "math/so3.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

struct Window {
  std::vector<WindowClone> truth, estimate;
  std::map<int64_t, std::vector<WindowBearing>> tracks;
  Eigen::Matrix3d R_C_I;
  Eigen::Vector3d p_C_I;
};

// 11 clones at 10 Hz along a curve (1 m/s forward, turning), 60 points 2-8 m ahead; the
// estimate's clones off by dp + dv dt (the attitudes exact); bearings with noise_rad.
Window MakeWindow(const Eigen::Vector3d& dp, const Eigen::Vector3d& dv, double noise_rad,
                  double speed_mps, uint64_t seed) {
  sim::SimRng rng = testing::TestRng(seed);
  Window w;
  // Camera looking along the IMU's x axis (z_C = x_I).
  w.R_C_I << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  w.p_C_I = Eigen::Vector3d(0.02, -0.01, 0.05);
  for (int i = 0; i < 11; ++i) {
    const double t = 0.1 * i;
    WindowClone c;
    c.dt_s = t;
    c.R_G_I = so3::Exp(Eigen::Vector3d(0.05 * std::sin(3 * t), 0.03 * t, 0.4 * t));
    c.p_G_I = speed_mps * Eigen::Vector3d(t, 0.2 * t * t, 0.05 * std::sin(2 * t));
    w.truth.push_back(c);
    WindowClone e = c;
    e.p_G_I = c.p_G_I - dp - dv * t;
    w.estimate.push_back(e);
  }
  for (int64_t j = 0; j < 60; ++j) {
    // A point ahead of the first camera.
    const double depth = rng.Uniform(2.0, 8.0);
    const Eigen::Vector3d ray(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.4, 0.4), 1.0);
    const WindowClone& c0 = w.truth.front();
    const Eigen::Vector3d p_C0 = depth * ray;
    const Eigen::Vector3d p_G_f =
        c0.R_G_I * (w.R_C_I.transpose() * (p_C0 - w.p_C_I)) + c0.p_G_I;
    for (int i = 0; i < 11; ++i) {
      const WindowClone& c = w.truth[static_cast<size_t>(i)];
      const Eigen::Vector3d p_C = w.R_C_I * c.R_G_I.transpose() * (p_G_f - c.p_G_I) + w.p_C_I;
      if (p_C.z() < 0.5) continue;
      Eigen::Vector3d b = p_C.normalized();
      const Eigen::Vector3d n = testing::NormalVector<3>(&rng);
      b = (so3::Exp(noise_rad * n) * b).normalized();
      w.tracks[j].push_back({i, b});
    }
  }
  return w;
}

TEST(WindowVelocity, RecoversTheVelocityErrorAcrossTheMotionWithoutNoise) {
  // The motion is mostly along x: the scale direction found is near it, and the error across
  // it is recovered exactly.
  const Eigen::Vector3d dv(0.0, -0.5, 0.3);
  const Window w = MakeWindow(Eigen::Vector3d(0.3, -0.2, 0.1), dv, 0.0, 1.0, 1);
  const WindowVelocityResult r =
      SolveWindowVelocityError(w.estimate, w.R_C_I, w.p_C_I, w.tracks, 1e-6, 0.5);
  ASSERT_TRUE(r.ok) << r.why;
  EXPECT_GE(r.tracks_used, 50);
  const Eigen::Vector3d u = r.scale_direction_G;
  EXPECT_GT(std::abs(u.x()), 0.9) << u.transpose();
  EXPECT_LT((r.dv_G - (dv - u * u.dot(dv))).norm(), 1e-6) << r.dv_G.transpose();
}

TEST(WindowVelocity, LeavesTheScaleAtThePriorAndRecoversTheRestWithPixelNoise) {
  // 1.5 px at 460 px focal length; a velocity error larger than the motion (0.6 m/s along x)
  // and across it: the estimated clones move backwards and sideways, so that most points
  // triangulate behind a camera. Across the motion the error is found to a few cm/s; along
  // it (the scale) nothing is estimated.
  const Eigen::Vector3d dv(-1.1, 0.7, -0.4);
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Window w = MakeWindow(Eigen::Vector3d::Zero(), dv, 1.5 / 460.0, 0.6, seed);
    const WindowVelocityResult r =
        SolveWindowVelocityError(w.estimate, w.R_C_I, w.p_C_I, w.tracks, 1.5 / 460.0, 0.5);
    ASSERT_TRUE(r.ok) << r.why;
    const Eigen::Vector3d u = r.scale_direction_G;
    const Eigen::Vector3d across = dv - u * u.dot(dv);
    EXPECT_LT((r.dv_G - across).norm(), 0.05) << "seed " << seed << ": " << r.dv_G.transpose();
    EXPECT_LT(std::abs(u.dot(r.dv_G)), 1e-9);
    EXPECT_GT(std::abs(u.x()), 0.8) << u.transpose();
  }
}

TEST(WindowVelocity, RefusesAWindowWithoutParallax) {
  // No translation (a rotation in place): every point's rays meet at the camera centre, no
  // point can be placed, and the velocity is not separable from the depths.
  const Window still = MakeWindow(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.0, 0.0, 3);
  const WindowVelocityResult r =
      SolveWindowVelocityError(still.estimate, still.R_C_I, still.p_C_I, still.tracks, 1e-3, 0.5);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.why.empty());
}

}  // namespace
}  // namespace tdvio

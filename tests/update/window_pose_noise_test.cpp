// The first window's process noise (update/window_pose_noise.h; docs/math/map_update.md,
// "Process noise in the first window"): the recursion against the direct propagation over
// one interval, its cross terms, its order, and the folding of the noise into a window's rows
// (FoldPoseNoise, update/map_iterated_update.h) against the dense marginal noise.
#include "update/window_pose_noise.h"

#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "filter/synthetic_motion.h"
#include "sim/sim_config.h"
#include "update/map_iterated_update.h"

namespace tdvio {
namespace {

constexpr int64_t kTs = 2000000000;  // the state's time [ns]

struct Scene {
  testing_motion::Motion motion;
  ImuBuffer imu;
  std::unique_ptr<Propagator> prop;
  ImuStateValue x_s;
};

Scene MakeScene() {
  Scene s;
  for (const ImuSample& x : testing_motion::MakeImu(s.motion, 0, SecondsToNs(3.0), 5000000)) {
    s.imu.Add(x);
  }
  ImuNoise n = sim::ImuSimConfig::XsensNoise();  // the ks-board scenarios' IMU
  n.rate_hz = 200;
  s.prop = std::make_unique<Propagator>(PropagatorOptions(), n);
  const double t = 1e-9 * kTs;
  s.x_s.q_G_I = Eigen::Quaterniond(s.motion.R_G_I(t));
  s.x_s.p_G_I = s.motion.p(t);
  s.x_s.v_G_I = s.motion.v(t);
  return s;
}

// Phi and Q of the IMU from t0 (value x0) to t1 > t0.
void PhiQ(const Scene& s, const ImuStateValue& x0, int64_t t0, int64_t t1, Matrix15d* Phi,
          Matrix15d* Q) {
  ImuStateValue x1;
  ASSERT_TRUE(s.prop->PredictValue(s.imu, x0, t0, t1, &x1, Phi, Q).ok);
}

ImuStateValue Shifted(const Scene& s, int64_t t) {
  ImuStateValue x;
  EXPECT_TRUE(s.prop->ShiftValue(s.imu, s.x_s, kTs, t, &x).ok);
  return x;
}

TEST(WindowPoseNoise, ChainEqualsTheDirectPropagationAndCrossTermsFollowPhi) {
  const Scene s = MakeScene();
  const int64_t t1 = kTs - 600000000, t2 = kTs - 250000000;  // 0.6 s and 0.25 s before
  Eigen::MatrixXd C;
  std::string why;
  // Frames in time order, the last at the state's time.
  ASSERT_TRUE(WindowPoseNoise(s.x_s, kTs, {t1 - kTs, t2 - kTs, 0}, s.imu, *s.prop, &C, &why))
      << why;
  ASSERT_EQ(C.rows(), 18);
  // The frame at t_s: no noise.
  EXPECT_EQ((C.bottomRightCorner<6, 6>().norm()), 0.0);
  EXPECT_EQ((C.block<12, 6>(0, 12).norm()), 0.0);
  // The older frame from one propagation over [t1, t_s]: Phi^-1 Q Phi^-T.
  Matrix15d Phi_1s, Q_1s, Phi_2s, Q_2s, Phi_12, Q_12;
  PhiQ(s, Shifted(s, t1), t1, kTs, &Phi_1s, &Q_1s);
  PhiQ(s, Shifted(s, t2), t2, kTs, &Phi_2s, &Q_2s);
  PhiQ(s, Shifted(s, t1), t1, t2, &Phi_12, &Q_12);
  const Matrix15d C11 = Phi_1s.inverse() * Q_1s * Phi_1s.inverse().transpose();
  const Matrix15d C22 = Phi_2s.inverse() * Q_2s * Phi_2s.inverse().transpose();
  const Matrix15d C12 = Phi_12.inverse() * C22;
  const double scale = C11.topLeftCorner<6, 6>().norm();
  ASSERT_GT(scale, 0.0);
  EXPECT_LT((C.block<6, 6>(0, 0) - C11.topLeftCorner<6, 6>()).norm(), 1e-6 * scale);
  EXPECT_LT((C.block<6, 6>(6, 6) - C22.topLeftCorner<6, 6>()).norm(), 1e-6 * scale);
  EXPECT_LT((C.block<6, 6>(0, 6) - C12.topLeftCorner<6, 6>()).norm(), 1e-6 * scale);
  EXPECT_LT((C - C.transpose()).norm(), 1e-12 * scale);
  // The attitude noise of 0.6 s of gyro noise (8.7e-4 rad/s/sqrt(Hz)): 0.67 mrad per axis.
  EXPECT_NEAR(std::sqrt(C(0, 0)), 8.7e-4 * std::sqrt(0.6), 0.2 * 8.7e-4 * std::sqrt(0.6));
  // Positive semi-definite.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-9 * scale);
}

TEST(WindowPoseNoise, FollowsTheFramesOrderAndRejectsALaterFrame) {
  const Scene s = MakeScene();
  Eigen::MatrixXd A, B;
  std::string why;
  ASSERT_TRUE(WindowPoseNoise(s.x_s, kTs, {-500000000, -100000000, 0}, s.imu, *s.prop, &A, &why));
  ASSERT_TRUE(WindowPoseNoise(s.x_s, kTs, {0, -500000000, -100000000}, s.imu, *s.prop, &B, &why));
  // B's frames are A's (2, 0, 1).
  const int perm[3] = {2, 0, 1};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT((B.block<6, 6>(6 * i, 6 * j) - A.block<6, 6>(6 * perm[i], 6 * perm[j])).norm(),
                1e-15 + 1e-9 * A.norm());
    }
  }
  EXPECT_FALSE(WindowPoseNoise(s.x_s, kTs, {-100000000, 50000000}, s.imu, *s.prop, &A, &why));
  EXPECT_NE(why.find("after the state's time"), std::string::npos) << why;
  // Beyond the IMU data.
  EXPECT_FALSE(WindowPoseNoise(s.x_s, kTs, {-SecondsToNs(2.5)}, s.imu, *s.prop, &A, &why));
}

TEST(FoldPoseNoise, GivesTheDenseMarginalNoisesInformationAndObjective) {
  std::mt19937 rng(7);
  std::normal_distribution<double> N(0.0, 1.0);
  const int rows = 40, n = 5, frames = 2, g = 6 * frames;
  MapLinearization lin;
  lin.H = Eigen::MatrixXd::NullaryExpr(rows, n, [&]() { return N(rng); });
  lin.G = Eigen::MatrixXd::Zero(rows, g);
  lin.G.topLeftCorner(rows / 2, 6) =
      Eigen::MatrixXd::NullaryExpr(rows / 2, 6, [&]() { return N(rng); });
  lin.G.bottomRightCorner(rows / 2, 6) =
      Eigen::MatrixXd::NullaryExpr(rows / 2, 6, [&]() { return N(rng); });
  lin.r = Eigen::VectorXd::NullaryExpr(rows, [&]() { return N(rng); });
  const Eigen::MatrixXd L = Eigen::MatrixXd::NullaryExpr(g, g, [&]() { return 0.3 * N(rng); });
  const Eigen::MatrixXd S = L * L.transpose();
  // Dense: W = (I + G S G^T)^-1.
  Eigen::MatrixXd cov = lin.G * S * lin.G.transpose();
  cov.diagonal().array() += 1.0;
  const Eigen::MatrixXd W = cov.inverse();
  const Eigen::MatrixXd info = lin.H.transpose() * W * lin.H;
  const Eigen::VectorXd b = lin.H.transpose() * W * lin.r;
  const double obj = lin.r.dot(W * lin.r);

  MapLinearization folded = lin;
  double dropped = -1.0;
  ASSERT_TRUE(FoldPoseNoise(&folded, S, &dropped));
  EXPECT_EQ(folded.G.size(), 0);
  EXPECT_LE(folded.r.size(), n + g);
  EXPECT_LT((folded.H.transpose() * folded.H - info).norm(), 1e-9 * info.norm());
  EXPECT_LT((folded.H.transpose() * folded.r - b).norm(), 1e-9 * b.norm());
  EXPECT_NEAR(folded.r.squaredNorm() + dropped, obj, 1e-9 * obj);
  // Without the noise the information would be H^T H: larger, i.e. the test can tell.
  EXPECT_GT((lin.H.transpose() * lin.H - info).norm(), 0.1 * info.norm());

  // G's columns must match the noise.
  MapLinearization bad = lin;
  EXPECT_THROW(FoldPoseNoise(&bad, Eigen::MatrixXd::Identity(6, 6), &dropped), FilterError);
}

}  // namespace
}  // namespace tdvio

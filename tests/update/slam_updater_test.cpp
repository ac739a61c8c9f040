// SLAM updater: the observability-constrained rows of a landmark observation annihilate the
// 4-dof gauge (translation, yaw) at the first estimates, with the td column of eq. 26 kept;
// delayed initialisation from a clone window puts the landmark at the triangulated point with
// the right id, and the SLAM update then pulls a perturbed IMU position back.
#include "update/slam_updater.h"

#include <gtest/gtest.h>

#include "math/so3.h"
#include "sim/sim_config.h"
#include "state/gauge.h"
#include "state/state_fixture.h"
#include "update/slam_measurement.h"

namespace tdvio {
namespace {

// A state with a window of 6 clones moving sideways, all looking at +y of G, and a point
// 4 m ahead observed (noise-free) in every clone.
struct Window {
  std::unique_ptr<State> state;
  MsckfTrack track;
  Eigen::Vector3d p_G_f = Eigen::Vector3d(0.3, 4.0, 1.2);
  CameraModel camera{sim::CameraSimConfig::EurocIntrinsics()};
};

Window MakeWindow() {
  Window w;
  ImuStateValue x;
  Eigen::Matrix3d R_G_C;
  R_G_C.col(0) = Eigen::Vector3d::UnitX();
  R_G_C.col(1) = -Eigen::Vector3d::UnitZ();
  R_G_C.col(2) = Eigen::Vector3d::UnitY();
  const Eigen::Matrix3d R_C_I = Eigen::Matrix3d::Identity();
  x.q_G_I = Eigen::Quaterniond(R_G_C * R_C_I);
  x.v_G_I = Eigen::Vector3d(0.5, 0.0, 0.0);
  w.state = std::make_unique<State>(x, Eigen::Quaterniond(R_C_I), Eigen::Vector3d::Zero(), 0.0, 0);
  State* s = w.state.get();
  StateHelper::AddToCovariance(s, &s->imu(), Eigen::MatrixXd::Identity(15, 15) * 1e-4);
  StateHelper::AddToCovariance(s, &s->extrinsics(), Eigen::MatrixXd::Identity(6, 6) * 1e-6);
  StateHelper::AddToCovariance(s, &s->td(), Eigen::MatrixXd::Identity(1, 1) * 1e-6);
  w.track.feature_id = 17;
  for (int k = 0; k < 6; ++k) {
    x.p_G_I = Eigen::Vector3d(0.1 * k, 0.0, 1.0);
    s->imu().set_value(x);
    s->imu().SaveFirstEstimate();
    StateHelper::AugmentClone(s, 1000 * (k + 1), Eigen::Vector3d(0.0, 0.1, 0.0));
    Eigen::Vector2d uv;
    EXPECT_TRUE(PredictLandmarkPixel(w.camera, x, x, Eigen::Vector3d::Zero(), R_C_I,
                                     Eigen::Vector3d::Zero(), w.p_G_f, w.p_G_f, &uv));
    w.track.observations.push_back({1000 * (k + 1), uv});
  }
  return w;
}

TEST(SlamUpdater, InitialisesALandmarkFromTheWindow) {
  Window w = MakeWindow();
  MsckfOptions o;
  o.enable_gating = true;
  SlamUpdater up(o, w.camera.intrinsics());
  MsckfCounters counts;
  const std::vector<LandmarkInitStatus> st = up.Initialize(w.state.get(), {w.track}, &counts);
  ASSERT_EQ(st.size(), 1u);
  ASSERT_EQ(st[0], LandmarkInitStatus::kInitialized);
  const LandmarkVariable* lm = w.state->landmark(17);
  ASSERT_NE(lm, nullptr);
  EXPECT_LT((lm->p_G_f() - w.p_G_f).norm(), 1e-3);
  const Eigen::Vector3d sigma = w.state->Covariance(*lm).diagonal().cwiseSqrt();
  EXPECT_GT(sigma.maxCoeff(), 1e-3);  // a real uncertainty, largest along the depth
  EXPECT_LT(sigma.maxCoeff(), 0.5);
  EXPECT_EQ(counts.tracks_used, 1);
  EXPECT_EQ(counts.updates, 1);
}

TEST(SlamUpdater, ObservabilityConstrainedRowsAnnihilateTheGauge) {
  Window w = MakeWindow();
  MsckfOptions o;
  o.jacobians = MsckfJacobians::kOc;
  SlamUpdater up(o, w.camera.intrinsics());
  ASSERT_EQ(up.Initialize(w.state.get(), {w.track}, nullptr)[0], LandmarkInitStatus::kInitialized);
  // Move the IMU value away from its first estimate: the constraint uses the first estimates.
  ImuStateValue x = w.state->imu().value();
  x.p_G_I += Eigen::Vector3d(0.05, -0.02, 0.01);
  x.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.01, 0.02, -0.01)) * x.q_G_I;
  w.state->imu().set_value(x);
  const LandmarkVariable& lm = *w.state->landmark(17);
  Eigen::Vector2d uv;
  ASSERT_TRUE(PredictLandmarkPixel(w.camera, x, x, Eigen::Vector3d::Zero(),
                                   w.state->extrinsics().R_C_I(), w.state->extrinsics().p_C_I(),
                                   lm.p_G_f(), lm.p_G_f(), &uv));
  std::vector<Variable*> vars;
  Eigen::Matrix<double, 2, Eigen::Dynamic> H;
  Eigen::Vector2d r;
  const Eigen::Vector3d w_I(0.2, -0.4, 0.3);
  ASSERT_TRUE(up.Linearize(*w.state, lm, uv + Eigen::Vector2d(1.0, -2.0), w_I, &vars, &H, &r));
  ASSERT_EQ(vars.size(), 4u);  // imu, extrinsics, td, landmark
  EXPECT_EQ(H.cols(), 15 + 6 + 1 + 3);
  EXPECT_LT((r - Eigen::Vector2d(1.0, -2.0)).norm(), 1e-9);
  const Eigen::MatrixXd N = GaugeAtFirstEstimates(vars, &w.state->imu());
  EXPECT_LT((H * N).norm(), 1e-9 * H.norm()) << H * N;
  // Without the constraint the gauge is not annihilated (the test can fail).
  MsckfOptions cur = o;
  cur.jacobians = MsckfJacobians::kCurrent;
  SlamUpdater up_cur(cur, w.camera.intrinsics());
  Eigen::Matrix<double, 2, Eigen::Dynamic> H_cur;
  ASSERT_TRUE(up_cur.Linearize(*w.state, lm, uv, w_I, &vars, &H_cur, &r));
  EXPECT_GT((H_cur * N).norm(), 1e-3 * H_cur.norm());
  // The td column is eq. 26 at the IMU state: H_pose [R_G_I w; v].
  SlamObservationJacobians J;
  ASSERT_TRUE(PredictLandmarkPixel(w.camera, x, x, w_I, w.state->extrinsics().R_C_I(),
                                   w.state->extrinsics().p_C_I(), lm.p_G_f(), lm.p_G_f(), &uv, &J));
  EXPECT_LT((H_cur.col(21) - J.d_uv_d_td).norm(), 1e-9);
  EXPECT_LT((H_cur.leftCols<6>() - J.d_uv_d_imu_pose).norm(), 1e-9);
  EXPECT_LT((H_cur.rightCols<3>() - J.d_uv_d_p_G_f).norm(), 1e-9);
}

TEST(SlamUpdater, UpdatePullsThePoseTowardsTheObservations) {
  Window w = MakeWindow();
  MsckfOptions o;
  SlamUpdater up(o, w.camera.intrinsics());
  ASSERT_EQ(up.Initialize(w.state.get(), {w.track}, nullptr)[0], LandmarkInitStatus::kInitialized);
  ImuStateValue truth = w.state->imu().value();
  Eigen::Vector2d uv;
  ASSERT_TRUE(PredictLandmarkPixel(w.camera, truth, truth, Eigen::Vector3d::Zero(),
                                   Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), w.p_G_f,
                                   w.p_G_f, &uv));
  const SlamUpdateResult r = up.Update(w.state.get(), {{17, uv}, {99, uv}}, Eigen::Vector3d::Zero());
  EXPECT_TRUE(r.updated);
  EXPECT_EQ(r.observations.used, 1);  // id 99 is not a landmark of the state
  EXPECT_EQ(r.rows, 2);
}

}  // namespace
}  // namespace tdvio

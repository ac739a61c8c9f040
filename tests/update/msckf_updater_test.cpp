// MSCKF updater: Jacobians by central differences, FEJ observability (global position and
// yaw in the null space), rejection counters, and Monte Carlo consistency of the update on a
// seeded clone window (NEES and gate rate).
#include "update/msckf_updater.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "math/so3.h"
#include "sim/sim_config.h"
#include "state/state_helper.h"
#include "update/feature_linearity.h"
#include "update/nullspace.h"
#include "test_support/numeric_diff.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

// EuRoC's cam0 T_I_C (body = IMU), inverted to T_C_I.
void EurocExtrinsics(Eigen::Quaterniond* q_C_I, Eigen::Vector3d* p_C_I) {
  Eigen::Matrix3d R_I_C;
  R_I_C << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.0257744366974, 0.00375618835797, 0.999660727178;
  const Eigen::Vector3d p_I_C(-0.0216401454975, -0.064676986768, 0.00981073058949);
  const Eigen::Matrix3d R_C_I = so3::Orthonormalize(R_I_C.transpose());
  *q_C_I = Eigen::Quaterniond(R_C_I);
  *p_C_I = -R_C_I * p_I_C;
}

struct Pose {
  Eigen::Quaterniond q_G_I;
  Eigen::Vector3d p_G_I;
};

// A clone window with its truth, built through the real StateHelper: IMU prior, then for
// each frame the IMU value is set to the true pose, its covariance grows (Phi = I, Q > 0)
// and a clone is augmented (with the td column [R w; v]).
struct Scene {
  CameraModel camera{sim::CameraSimConfig::EurocIntrinsics()};
  Eigen::Quaterniond q_C_I;
  Eigen::Vector3d p_C_I;
  double td_s = 0.01;
  std::vector<int64_t> keys;
  std::vector<Pose> truth;          // true clone poses
  ImuStateValue imu_truth;
  std::vector<Eigen::Vector3d> landmarks;
  std::unique_ptr<State> state;
};

Scene MakeScene(int n_clones, int n_landmarks, sim::SimRng* rng) {
  Scene s;
  EurocExtrinsics(&s.q_C_I, &s.p_C_I);
  // Cameras look along +y of G (camera z = G y, camera x = G x, camera y = -G z).
  Eigen::Matrix3d R_G_C0;
  R_G_C0.col(0) = Eigen::Vector3d::UnitX();
  R_G_C0.col(1) = -Eigen::Vector3d::UnitZ();
  R_G_C0.col(2) = Eigen::Vector3d::UnitY();
  const Eigen::Matrix3d R_G_I0 = R_G_C0 * s.q_C_I.toRotationMatrix();
  const Eigen::Vector3d v(1.0, 0.1, 0.05);
  for (int k = 0; k < n_clones; ++k) {
    const double t = 0.1 * k;
    Pose p;
    p.q_G_I = Eigen::Quaterniond(
        so3::Exp(Eigen::Vector3d(0.05 * std::sin(3 * t), 0.03 * std::cos(2 * t), 0.1 * t)) * R_G_I0);
    p.p_G_I = v * t + Eigen::Vector3d(0.0, 0.05 * std::sin(5 * t), 0.03 * std::cos(4 * t));
    s.truth.push_back(p);
    s.keys.push_back(1000000000LL + 100000000LL * k);
  }
  // Landmarks in front of the middle camera, 3-10 m deep, spread over the image.
  const Pose& mid = s.truth[n_clones / 2];
  const Eigen::Matrix3d R_G_Cm = mid.q_G_I.toRotationMatrix() * s.q_C_I.toRotationMatrix().transpose();
  const Eigen::Vector3d p_G_Cm = mid.p_G_I - R_G_Cm * s.p_C_I;
  for (int j = 0; j < n_landmarks; ++j) {
    const double depth = 3.0 + 3.5 * (rng->Uniform(-1.0, 1.0) + 1.0);
    const double ux = rng->Uniform(-1.0, 1.0), uy = rng->Uniform(-1.0, 1.0);
    const Eigen::Vector3d pc(0.5 * ux * depth, 0.35 * uy * depth, depth);
    s.landmarks.push_back(R_G_Cm * pc + p_G_Cm);
  }

  // The state: estimates equal the truth for now.
  s.imu_truth.q_G_I = s.truth[0].q_G_I;
  s.imu_truth.p_G_I = s.truth[0].p_G_I;
  s.imu_truth.v_G_I = v;
  s.state = std::make_unique<State>(s.imu_truth, s.q_C_I, s.p_C_I, s.td_s, s.keys[0]);
  State* st = s.state.get();
  Eigen::Matrix<double, 15, 1> sig;
  sig << 0.01, 0.01, 0.03, 0.05, 0.05, 0.05, 0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3, 0.02, 0.02, 0.02;
  StateHelper::AddToCovariance(st, &st->imu(), sig.array().square().matrix().asDiagonal());
  Eigen::Matrix<double, 6, 1> sig_ex;
  sig_ex << 0.01, 0.01, 0.01, 0.01, 0.01, 0.01;
  StateHelper::AddToCovariance(st, &st->extrinsics(), sig_ex.array().square().matrix().asDiagonal());
  StateHelper::AddToCovariance(st, &st->td(), Eigen::MatrixXd::Constant(1, 1, 0.002 * 0.002));
  Eigen::Matrix<double, 15, 1> q;
  q << 1e-3, 1e-3, 1e-3, 3e-3, 3e-3, 3e-3, 0.02, 0.02, 0.02, 1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3;
  for (int k = 0; k < n_clones; ++k) {
    const double t = 0.1 * k;
    ImuStateValue x = s.imu_truth;
    x.q_G_I = s.truth[k].q_G_I;
    x.p_G_I = s.truth[k].p_G_I;
    x.v_G_I = v + Eigen::Vector3d(0.5 * std::sin(3 * t), 0.3 * std::cos(2 * t), 0.0);
    st->imu().set_value(x);
    if (k > 0) {
      StateHelper::Propagate(st, {&st->imu()}, Eigen::MatrixXd::Identity(15, 15),
                             Eigen::MatrixXd(q.array().square().matrix().asDiagonal()),
                             s.keys[k]);
    }
    // A varying rate and velocity make the td column of each clone different, so td is
    // not a common (unobservable) shift of the whole window.
    StateHelper::AugmentClone(
        st, s.keys[k],
        Eigen::Vector3d(1.5 * std::sin(4 * t), 1.0 * std::cos(3 * t), 0.8 * std::sin(2 * t + 1)));
    if (k == n_clones - 1) s.imu_truth = x;
  }
  // Right after an augmentation P is singular (the new clone is a function of the IMU pose
  // and td); one more propagation step makes it PD, as it is in the filter by the next frame.
  StateHelper::Propagate(st, {&st->imu()}, Eigen::MatrixXd::Identity(15, 15),
                         Eigen::MatrixXd(q.array().square().matrix().asDiagonal()),
                         s.keys.back() + 1000000);
  return s;
}

// Perturbs the estimate by -e with e ~ N(0, P), so that truth [-] estimate = e, and makes
// the perturbed values the first estimates.
Eigen::VectorXd PerturbEstimate(State* st, sim::SimRng* rng) {
  const Eigen::VectorXd w = testing::NormalVector(rng, st->dim());
  Eigen::LLT<Eigen::MatrixXd> llt(st->covariance());
  const Eigen::VectorXd e = llt.matrixL() * w;
  for (Variable* v : st->estimated_variables()) {
    v->BoxPlus(-e.segment(v->id(), v->size()));
    v->SaveFirstEstimate();
  }
  return e;
}

// truth [-] estimate over the whole state, in the covariance order.
Eigen::VectorXd ErrorVector(const Scene& s) {
  const State& st = *s.state;
  Eigen::VectorXd e = Eigen::VectorXd::Zero(st.dim());
  const ImuState& imu = st.imu();
  e.segment<15>(imu.id()) = ImuStateValue::BoxMinus(s.imu_truth, imu.value());
  const Extrinsics& ex = st.extrinsics();
  e.segment<3>(ex.id()) = so3::LogQuat(s.q_C_I * ex.q_C_I().conjugate());
  e.segment<3>(ex.id() + 3) = s.p_C_I - ex.p_C_I();
  e(st.td().id()) = s.td_s - st.td().td_s();
  for (size_t k = 0; k < s.keys.size(); ++k) {
    const PoseVariable* c = st.clone(s.keys[k]);
    e.segment<3>(c->id()) = so3::LogQuat(s.truth[k].q_G_I * c->q_G_I().conjugate());
    e.segment<3>(c->id() + 3) = s.truth[k].p_G_I - c->p_G_I();
  }
  return e;
}

std::vector<MsckfTrack> Observe(const Scene& s, double sigma_px, sim::SimRng* rng) {
  std::vector<MsckfTrack> tracks;
  const Eigen::Matrix3d R_C_I = s.q_C_I.toRotationMatrix();
  for (size_t j = 0; j < s.landmarks.size(); ++j) {
    MsckfTrack tr;
    tr.feature_id = static_cast<int64_t>(j);
    for (size_t k = 0; k < s.keys.size(); ++k) {
      Eigen::Vector2d uv;
      if (!PredictPixel(s.camera, s.truth[k].q_G_I.toRotationMatrix(), s.truth[k].p_G_I, R_C_I,
                        s.p_C_I, s.landmarks[j], &uv)) {
        continue;
      }
      if (!s.camera.InImage(uv)) continue;
      tr.observations.push_back({s.keys[k], uv + sigma_px * testing::NormalVector<2>(rng)});
    }
    tracks.push_back(tr);
  }
  return tracks;
}

TEST(MsckfTrackCollector, EndsLostAndFullTracksAndForgetsMarginalisedFrames) {
  EXPECT_THROW(MsckfTrackCollector(1), InputError);
  MsckfTrackCollector c(3);
  auto obs = [](std::vector<int64_t> ids) {
    std::vector<FeatureObservation> v;
    for (int64_t id : ids) v.push_back({id, Eigen::Vector2d(id, 2.0 * id)});
    return v;
  };
  EXPECT_TRUE(c.AddFrame(10, obs({1, 2, 3})).empty());
  // 3 is lost at frame 20: it ends with its single observation.
  std::vector<MsckfTrack> e = c.AddFrame(20, obs({1, 2}));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].feature_id, 3);
  ASSERT_EQ(e[0].observations.size(), 1u);
  EXPECT_EQ(e[0].observations[0].t_cam_ns, 10);
  // 1 and 2 reach the maximum length (3) at frame 30 and end; 4 starts.
  e = c.AddFrame(30, obs({1, 2, 4}));
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].observations.size(), 3u);
  EXPECT_EQ(e[1].observations.back().t_cam_ns, 30);
  EXPECT_EQ(e[1].observations.back().uv_px, Eigen::Vector2d(2.0, 4.0));
  EXPECT_EQ(c.size(), 1u);
  // 1 restarts as a new track at its next observation.
  EXPECT_TRUE(c.AddFrame(40, obs({1, 4})).empty());
  EXPECT_EQ(c.size(), 2u);
  // Marginalising frame 30 drops 4's first observation; a track left empty disappears.
  c.RemoveFrame(30);
  c.RemoveFrame(40);
  EXPECT_EQ(c.size(), 0u);
}

TEST(MsckfTrackCollector, EndsTheLongTracksOnRequest) {
  MsckfTrackCollector c(5);
  auto obs = [](std::vector<int64_t> ids) {
    std::vector<FeatureObservation> v;
    for (int64_t id : ids) v.push_back({id, Eigen::Vector2d(id, 1.0)});
    return v;
  };
  EXPECT_TRUE(c.AddFrame(10, obs({1, 2})).empty());
  EXPECT_TRUE(c.AddFrame(20, obs({1, 2, 3})).empty());
  EXPECT_TRUE(c.AddFrame(30, obs({1, 2, 3})).empty());
  // 1 and 2 have 3 observations, 3 has 2: only the first two end.
  std::vector<MsckfTrack> e = c.EndTracksWithAtLeast(3);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].feature_id, 1);
  EXPECT_EQ(e[1].feature_id, 2);
  EXPECT_EQ(e[1].observations.size(), 3u);
  EXPECT_EQ(c.size(), 1u);
  // They restart at their next observation; 3 continues.
  EXPECT_TRUE(c.AddFrame(40, obs({1, 3})).empty());
  EXPECT_EQ(c.size(), 2u);
  e = c.EndTracksWithAtLeast(3);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].feature_id, 3);
  EXPECT_EQ(e[0].observations.size(), 3u);
}

TEST(MsckfUpdater, OptionsValidate) {
  MsckfOptions o;
  EXPECT_EQ(o.validate(), "");
  o.gating_probability = 1.0;
  EXPECT_NE(o.validate().find("gating_probability"), std::string::npos);
  o = MsckfOptions();
  o.pixel_sigma_px = 0.0;
  EXPECT_NE(o.validate().find("pixel_sigma_px"), std::string::npos);
  o = MsckfOptions();
  o.triangulation.min_depth_m = -1.0;
  EXPECT_NE(o.validate().find("triangulation.min_depth_m"), std::string::npos);
  o = MsckfOptions();
  o.min_track_length = 1;
  EXPECT_THROW(MsckfUpdater(o, sim::CameraSimConfig::EurocIntrinsics()), InputError);
}

TEST(MsckfUpdater, PredictPixelJacobiansMatchCentralDifferences) {
  sim::SimRng rng = testing::TestRng(21);
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R_G_I = so3::Exp(rng.Normal3());
    const Eigen::Vector3d p_G_I = rng.Normal3();
    const Eigen::Matrix3d R_C_I = so3::Exp(0.5 * rng.Normal3());
    const Eigen::Vector3d p_C_I = 0.1 * rng.Normal3();
    // A point in front of the camera.
    const Eigen::Matrix3d R_G_C = R_G_I * R_C_I.transpose();
    const Eigen::Vector3d p_G_C = p_G_I - R_G_C * p_C_I;
    const Eigen::Vector3d n = rng.Normal3();
    const Eigen::Vector3d pc(0.4 * n.x(), 0.3 * n.y(), 2.0 + std::abs(4.0 * n.z()));
    const Eigen::Vector3d p_f = R_G_C * pc + p_G_C;
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J_pose, J_ex;
    Eigen::Matrix<double, 2, 3> J_f;
    ASSERT_TRUE(PredictPixel(cam, R_G_I, p_G_I, R_C_I, p_C_I, p_f, &uv, &J_pose, &J_ex, &J_f));
    const double h = 1e-6;
    auto eval = [&](const Eigen::Matrix3d& Rgi, const Eigen::Vector3d& pgi,
                    const Eigen::Matrix3d& Rci, const Eigen::Vector3d& pci,
                    const Eigen::Vector3d& pf) {
      Eigen::Vector2d z;
      EXPECT_TRUE(PredictPixel(cam, Rgi, pgi, Rci, pci, pf, &z));
      return z;
    };
    // Left perturbations (error in G for the pose, in C for the extrinsics): R ⊞ d = Exp(d) R.
    auto left = [](const Eigen::Matrix3d& R, const Eigen::VectorXd& d) {
      return Eigen::Matrix3d(so3::Exp(Eigen::Vector3d(d)) * R);
    };
    const Eigen::MatrixXd n_th = testing::NumericJacobian(
        [&](const Eigen::Matrix3d& R) { return eval(R, p_G_I, R_C_I, p_C_I, p_f); }, R_G_I, 3, left, h);
    const Eigen::MatrixXd n_p = testing::NumericJacobian(
        [&](const Eigen::Vector3d& p) { return eval(R_G_I, p, R_C_I, p_C_I, p_f); }, p_G_I, h);
    const Eigen::MatrixXd n_phi = testing::NumericJacobian(
        [&](const Eigen::Matrix3d& R) { return eval(R_G_I, p_G_I, R, p_C_I, p_f); }, R_C_I, 3, left, h);
    const Eigen::MatrixXd n_pc = testing::NumericJacobian(
        [&](const Eigen::Vector3d& p) { return eval(R_G_I, p_G_I, R_C_I, p, p_f); }, p_C_I, h);
    const Eigen::MatrixXd n_f = testing::NumericJacobian(
        [&](const Eigen::Vector3d& p) { return eval(R_G_I, p_G_I, R_C_I, p_C_I, p); }, p_f, h);
    const double tol = 1e-5 * (1.0 + J_pose.norm());
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT((J_pose.col(i) - n_th.col(i)).norm(), tol)
          << "dθ_G " << i << ": " << testing::CompareJacobians(J_pose.leftCols<3>(), n_th);
      EXPECT_LT((J_pose.col(3 + i) - n_p.col(i)).norm(), tol)
          << "dp_G_I " << i << ": " << testing::CompareJacobians(J_pose.rightCols<3>(), n_p);
      EXPECT_LT((J_ex.col(i) - n_phi.col(i)).norm(), tol)
          << "dφ_C " << i << ": " << testing::CompareJacobians(J_ex.leftCols<3>(), n_phi);
      EXPECT_LT((J_ex.col(3 + i) - n_pc.col(i)).norm(), tol)
          << "dp_C_I " << i << ": " << testing::CompareJacobians(J_ex.rightCols<3>(), n_pc);
      EXPECT_LT((J_f.col(i) - n_f.col(i)).norm(), tol)
          << "dp_f " << i << ": " << testing::CompareJacobians(J_f, n_f);
    }
  }
}

TEST(MsckfUpdater, FeatureSystemMatchesCentralDifferencesThroughState) {
  sim::SimRng rng = testing::TestRng(22);
  Scene s = MakeScene(6, 5, &rng);
  PerturbEstimate(s.state.get(), &rng);
  const std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
  MsckfOptions o;
  o.jacobians = MsckfJacobians::kCurrent;
  const MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  State& st = *s.state;
  for (const MsckfTrack& tr : tracks) {
    MsckfFeatureSystem sys;
    ASSERT_EQ(up.Linearize(st, tr, &sys), MsckfTrackStatus::kUsed);
    ASSERT_TRUE(sys.with_extrinsics);
    const int m = static_cast<int>(sys.clone_keys.size());
    ASSERT_EQ(sys.H_x.rows(), 2 * m);
    ASSERT_EQ(sys.H_x.cols(), 6 * m + 6);
    // r(x) = z - h(x) with p_f held at the triangulated value; H = -dr/dx.
    auto residual = [&]() {
      Eigen::VectorXd r(2 * m);
      for (int k = 0; k < m; ++k) {
        const PoseVariable* c = st.clone(sys.clone_keys[k]);
        Eigen::Vector2d uv_hat;
        EXPECT_TRUE(PredictPixel(up.camera(), c->R_G_I(), c->p_G_I(), st.extrinsics().R_C_I(),
                                 st.extrinsics().p_C_I(), sys.p_G_f, &uv_hat));
        Eigen::Vector2d z = Eigen::Vector2d::Zero();
        for (const auto& ob : tr.observations)
          if (ob.t_cam_ns == sys.clone_keys[k]) z = ob.uv_px;
        r.segment<2>(2 * k) = z - uv_hat;
      }
      return r;
    };
    ASSERT_LT((residual() - sys.r).norm(), 1e-9);
    const double h = 1e-6;
    std::vector<Variable*> vars;
    for (int64_t t : sys.clone_keys) vars.push_back(st.clone(t));
    vars.push_back(&st.extrinsics());
    int col = 0;
    for (Variable* v : vars) {
      // -dr/ddx of the variable's own box-plus, applied in place and undone.
      auto residual_at = [&](const Eigen::VectorXd& dx) {
        v->BoxPlus(dx);
        const Eigen::VectorXd r = residual();
        v->BoxPlus(-dx);
        return Eigen::VectorXd(-r);
      };
      const Eigen::MatrixXd num =
          testing::NumericJacobian(residual_at, Eigen::VectorXd::Zero(v->size()), h);
      for (int i = 0; i < v->size(); ++i, ++col) {
        EXPECT_LT((sys.H_x.col(col) - num.col(i)).norm(), 1e-4 * (1.0 + num.col(i).norm()))
            << v->name() << " component " << i << ": "
            << testing::CompareJacobians(sys.H_x.middleCols(col - i, v->size()), num);
      }
    }
    // A clone not observed by the track has no column; td has none at all (eq. 37).
    EXPECT_EQ(col, sys.H_x.cols());
  }
}

// Unobservable directions of the visual measurement at the linearisation point (docs/math/
// msckf.md): 3 global translations and the yaw about G's z, built from the clones' FEJ.
Eigen::MatrixXd GaugeDirections(const State& st, const MsckfFeatureSystem& sys, bool use_fej) {
  const int m = static_cast<int>(sys.clone_keys.size());
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(6 * m + 6, 4);
  for (int k = 0; k < m; ++k) {
    const PoseVariable* c = st.clone(sys.clone_keys[k]);
    const Eigen::Vector3d p = use_fej ? c->p_G_I_fej() : c->p_G_I();
    N.block<3, 3>(6 * k + 3, 0).setIdentity();              // translation: dp_i = t
    N.block<3, 1>(6 * k, 3) = Eigen::Vector3d::UnitZ();      // yaw: dθ_i = e_z
    N.block<3, 1>(6 * k + 3, 3) = so3::Skew(Eigen::Vector3d::UnitZ()) * p;  // dp_i = e_z x p_i
  }
  return N;
}

TEST(MsckfUpdater, FejKeepsGlobalPositionAndYawUnobservable) {
  sim::SimRng rng = testing::TestRng(23);
  Scene s = MakeScene(8, 6, &rng);
  PerturbEstimate(s.state.get(), &rng);  // first estimates = these values
  const std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
  // Move the clones' current values away from their first estimates, as an update would.
  for (int64_t t : s.keys) {
    Eigen::Matrix<double, 6, 1> d;
    for (int i = 0; i < 6; ++i) d(i) = (i < 3 ? 0.01 : 0.05) * rng.Normal();
    s.state->clone(t)->BoxPlus(d);
  }
  for (bool fej : {true, false}) {
    MsckfOptions o;
    o.jacobians = fej ? MsckfJacobians::kFej : MsckfJacobians::kCurrent;
    o.triangulation.max_reprojection_error = 1.0;  // the moved clones no longer fit the data
    const MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
    double worst_fej = 0.0, worst_cur = 0.0;
    for (const MsckfTrack& tr : tracks) {
      MsckfFeatureSystem sys;
      ASSERT_EQ(up.Linearize(*s.state, tr, &sys), MsckfTrackStatus::kUsed);
      NullspaceProjectInPlace(&sys.H_f, &sys.H_x, &sys.r);
      const double scale = sys.H_x.norm();
      const Eigen::MatrixXd N_fej = GaugeDirections(*s.state, sys, true);
      const Eigen::MatrixXd N_cur = GaugeDirections(*s.state, sys, false);
      worst_fej = std::max(worst_fej, (sys.H_x * N_fej).norm() / (scale * N_fej.norm()));
      worst_cur = std::max(worst_cur, (sys.H_x * N_cur).norm() / (scale * N_cur.norm()));
    }
    if (fej) {
      // The first-estimate null space is exactly that of the update.
      EXPECT_LT(worst_fej, 1e-10);
    } else {
      // Without FEJ the update lies about the (first-estimate) gauge: it can move global
      // yaw/position, which is what makes a standard EKF-VIO inconsistent.
      EXPECT_GT(worst_fej, 1e-4);
      EXPECT_LT(worst_cur, 1e-10);
    }
  }
}

// The observability-constrained Jacobian (jacobians: oc; docs/math/msckf.md,
// "Observability-constrained Jacobians"): H* N_fej = 0 per feature before and after the
// null-space projection, whereas the current-estimate H violates it; when the first
// estimates equal the current values H* is the current-estimate H up to rounding.
TEST(MsckfUpdater, OcJacobianAnnihilatesTheFirstEstimateGaugeAndIsCurrentWhenFejIsCurrent) {
  sim::SimRng rng = testing::TestRng(31);
  Scene s = MakeScene(8, 6, &rng);
  PerturbEstimate(s.state.get(), &rng);  // first estimates = these values
  const std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
  auto make = [](MsckfJacobians j) {
    MsckfOptions o;
    o.jacobians = j;
    o.triangulation.max_reprojection_error = 1.0;  // the moved clones no longer fit the data
    return MsckfUpdater(o, sim::CameraSimConfig::EurocIntrinsics());
  };
  const MsckfUpdater oc = make(MsckfJacobians::kOc);
  const MsckfUpdater cur = make(MsckfJacobians::kCurrent);
  // Gauge over [clones, extrinsics, feature] at the first estimates (feature: current p_f).
  auto gauge = [&](const MsckfFeatureSystem& sys) {
    const Eigen::MatrixXd N_x = GaugeDirections(*s.state, sys, true);
    Eigen::MatrixXd N(N_x.rows() + 3, 4);
    N.topRows(N_x.rows()) = N_x;
    N.bottomRows<3>().leftCols<3>().setIdentity();
    N.bottomRows<3>().col(3) = Eigen::Vector3d::UnitZ().cross(sys.p_G_f);
    return N;
  };
  auto joined = [](const MsckfFeatureSystem& sys) {
    Eigen::MatrixXd H(sys.H_x.rows(), sys.H_x.cols() + 3);
    H << sys.H_x, sys.H_f;
    return H;
  };
  // 1. First estimates = current values: OC = current.
  for (const MsckfTrack& tr : tracks) {
    MsckfFeatureSystem a, b;
    ASSERT_EQ(oc.Linearize(*s.state, tr, &a), MsckfTrackStatus::kUsed);
    ASSERT_EQ(cur.Linearize(*s.state, tr, &b), MsckfTrackStatus::kUsed);
    EXPECT_LT((joined(a) - joined(b)).norm(), 1e-12 * joined(b).norm());
    EXPECT_LT((a.r - b.r).norm(), 1e-12 * (1.0 + b.r.norm()));
  }
  // 2. Move the clones away from their first estimates, as updates do (yaw and position
  // errors of an update along the track: 0.5 deg, 10 cm).
  for (int64_t t : s.keys) {
    Eigen::Matrix<double, 6, 1> d;
    for (int i = 0; i < 6; ++i) d(i) = (i < 3 ? 0.01 : 0.1) * rng.Normal();
    s.state->clone(t)->BoxPlus(d);
  }
  double worst_oc = 0.0, worst_oc_projected = 0.0, worst_cur = 0.0, max_change = 0.0;
  for (const MsckfTrack& tr : tracks) {
    MsckfFeatureSystem a, b;
    ASSERT_EQ(oc.Linearize(*s.state, tr, &a), MsckfTrackStatus::kUsed);
    ASSERT_EQ(cur.Linearize(*s.state, tr, &b), MsckfTrackStatus::kUsed);
    const Eigen::MatrixXd N = gauge(a);
    const Eigen::MatrixXd Ha = joined(a), Hb = joined(b);
    worst_oc = std::max(worst_oc, (Ha * N).norm() / (Ha.norm() * N.norm()));
    worst_cur = std::max(worst_cur, (Hb * N).norm() / (Hb.norm() * N.norm()));
    max_change = std::max(max_change, (Ha - Hb).norm() / Hb.norm());
    // The change is minimal: H - H* lies in the row span of N^T (orthogonal projection).
    const Eigen::MatrixXd Pn = N * (N.transpose() * N).inverse() * N.transpose();
    EXPECT_LT(((Hb - Ha) - (Hb - Ha) * Pn).norm(), 1e-12 * Hb.norm());
    // After the left null-space projection of H_f*, the clone/extrinsic block keeps it.
    ASSERT_EQ(a.r, b.r);  // same triangulation and residual
    NullspaceProjectInPlace(&a.H_f, &a.H_x, &a.r);
    const Eigen::MatrixXd N_x = GaugeDirections(*s.state, a, true);
    worst_oc_projected =
        std::max(worst_oc_projected, (a.H_x * N_x).norm() / (a.H_x.norm() * N_x.norm()));
  }
  std::printf("OC: |H* N| %.3g (projected %.3g), current |H N| %.3g, |H* - H| / |H| <= %.3g\n",
              worst_oc, worst_oc_projected, worst_cur, max_change);
  EXPECT_LT(worst_oc, 1e-12);
  EXPECT_LT(worst_oc_projected, 1e-10);
  EXPECT_GT(worst_cur, 1e-4);
  EXPECT_LT(max_change, 0.1);  // a small correction of an accurate Jacobian
  EXPECT_GT(max_change, 1e-6);
}

TEST(MsckfUpdater, ObservabilityConstraintRejectsSizeMismatch) {
  Eigen::MatrixXd H_x = Eigen::MatrixXd::Ones(4, 12), H_f = Eigen::MatrixXd::Ones(4, 3);
  const std::vector<Eigen::Vector3d> p(2, Eigen::Vector3d::Zero());
  EXPECT_THROW(ApplyObservabilityConstraint(p, true, Eigen::Vector3d::Zero(), &H_x, &H_f),
               InputError);  // 2 clones + extrinsics = 18 columns
  EXPECT_NO_THROW(ApplyObservabilityConstraint(p, false, Eigen::Vector3d::Zero(), &H_x, &H_f));
}

TEST(MsckfUpdater, RejectionCounters) {
  sim::SimRng rng = testing::TestRng(24);
  Scene s = MakeScene(6, 4, &rng);
  std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
  ASSERT_EQ(tracks.size(), 4u);
  // 0: too short (2 observations). 1: NaN pixel + a frame with no clone + a duplicate.
  // 2: a 40 px outlier (triangulation: large reprojection error). 3: good.
  tracks[0].observations.resize(2);
  tracks[1].observations[0].uv_px.x() = std::numeric_limits<double>::quiet_NaN();
  tracks[1].observations.push_back({42, Eigen::Vector2d(100, 100)});
  tracks[1].observations.push_back(tracks[1].observations[2]);
  tracks[2].observations[3].uv_px += Eigen::Vector2d(40, -30);
  MsckfUpdater up(MsckfOptions(), sim::CameraSimConfig::EurocIntrinsics());
  const MsckfUpdateResult res = up.Update(s.state.get(), tracks);
  const MsckfCounters& c = res.counts;
  EXPECT_EQ(c.tracks, 4);
  EXPECT_EQ(c.too_short, 1);
  EXPECT_EQ(c.observations_undistort_failed, 1);
  EXPECT_EQ(c.observations_without_clone, 1);
  EXPECT_EQ(c.observations_duplicate, 1);
  EXPECT_EQ(c.triangulation_failed, 1);
  EXPECT_EQ(c.triangulation[static_cast<int>(TriangulationStatus::kLargeReprojectionError)], 1);
  EXPECT_EQ(c.tracks_used, 2);
  EXPECT_EQ(c.tracks_rejected(), 2);
  EXPECT_TRUE(res.updated);
  EXPECT_EQ(up.counters().tracks_used, 2);
  EXPECT_NE(c.Summary().find("large_reprojection_error=1"), std::string::npos) << c.Summary();
}

// max_feature_relative_sigma: a track beyond it is not used (and counted), but only once
// td's sigma is at or below feature_test_max_td_sigma_s (the scene's: 2 ms).
TEST(MsckfUpdater, PoorlyConditionedTracksAreNotUsedOnceTdHasSettled) {
  sim::SimRng rng = testing::TestRng(32);
  Scene s = MakeScene(6, 4, &rng);
  const std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
  MsckfOptions o;
  o.pixel_sigma_px = 0.5;
  std::vector<double> rel;
  {
    MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
    for (const MsckfTrack& t : tracks) {
      MsckfFeatureSystem sys;
      ASSERT_EQ(up.Linearize(*s.state, t, &sys), MsckfTrackStatus::kUsed);
      rel.push_back(FeatureRelativeSigma(*s.state, sys, o.pixel_sigma_px));
      EXPECT_TRUE(std::isfinite(rel.back()) && rel.back() > 0.0);
    }
  }
  std::vector<double> sorted = rel;
  std::sort(sorted.begin(), sorted.end());
  o.max_feature_relative_sigma = 0.5 * (sorted[1] + sorted[2]);  // two pass, two do not
  const double td_sigma_s = std::sqrt(s.state->Covariance(s.state->td())(0, 0));
  ASSERT_NEAR(td_sigma_s, 0.002, 1e-3);
  for (const double td_max : {0.5 * td_sigma_s, 2.0 * td_sigma_s, 0.0}) {
    o.feature_test_max_td_sigma_s = td_max;
    sim::SimRng same = testing::TestRng(32);
    Scene copy = MakeScene(6, 4, &same);  // the scene of s, before its update
    MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
    const MsckfUpdateResult res = up.Update(copy.state.get(), tracks);
    const bool applied = td_max == 0.0 || td_max >= td_sigma_s;
    EXPECT_EQ(res.counts.poorly_conditioned, applied ? 2 : 0) << "td_max " << td_max;
    EXPECT_EQ(res.counts.tracks_used, applied ? 2 : 4) << res.counts.Summary();
    EXPECT_EQ(res.counts.tracks_rejected(), applied ? 2 : 0);
    if (applied) EXPECT_NE(res.counts.Summary().find("poorly_conditioned=2"), std::string::npos);
  }
}

// second_order_inflation: the update takes less information from the same tracks (R
// larger), and exactly the plain update's at scale 0.
TEST(MsckfUpdater, SecondOrderInflationWeakensTheUpdate) {
  MsckfOptions o;
  o.pixel_sigma_px = 0.5;
  double trace[2] = {0.0, 0.0};
  for (int with = 0; with < 2; ++with) {
    sim::SimRng rng = testing::TestRng(33);
    Scene s = MakeScene(6, 6, &rng);
    const std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
    o.second_order_inflation = with ? 1.0 : 0.0;
    MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
    const MsckfUpdateResult res = up.Update(s.state.get(), tracks);
    ASSERT_TRUE(res.updated);
    EXPECT_EQ(res.counts.tracks_used, 6) << res.counts.Summary();
    trace[with] = s.state->Covariance(s.state->extrinsics()).trace();
  }
  EXPECT_GT(trace[1], trace[0]);
  EXPECT_LT(trace[1], 1.5 * trace[0]);  // a second-order term: small on this scene
}

TEST(MsckfUpdater, ChiSquareGateRejectsOutlier) {
  sim::SimRng rng = testing::TestRng(25);
  Scene s = MakeScene(8, 3, &rng);
  std::vector<MsckfTrack> tracks = Observe(s, 0.5, &rng);
  tracks[1].observations[4].uv_px += Eigen::Vector2d(8, 6);  // 10 px: passes triangulation
  MsckfOptions o;
  o.pixel_sigma_px = 0.5;
  o.triangulation.max_reprojection_error = 1.0;  // leave outliers to the gate
  MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  const MsckfUpdateResult res = up.Update(s.state.get(), tracks);
  EXPECT_EQ(res.counts.gated, 1) << res.counts.Summary();
  EXPECT_EQ(res.counts.tracks_used, 2);
  // The gate threshold is the chi-square quantile (dof 1: 3.841 at 95%).
  EXPECT_NEAR(up.GateThreshold(1), 3.841458820694124, 1e-6);
}

// trace Cov(p_G_I(b) - p_G_I(a)) of two clones: the relative position uncertainty.
double RelativeVariance(const State& st, int64_t a, int64_t b, int block) {
  const Eigen::MatrixXd P = st.Covariance({st.clone(a), st.clone(b)});
  Eigen::Matrix<double, 3, 12> D = Eigen::Matrix<double, 3, 12>::Zero();
  D.block<3, 3>(0, block) = -Eigen::Matrix3d::Identity();
  D.block<3, 3>(0, 6 + block) = Eigen::Matrix3d::Identity();
  return (D * P * D.transpose()).trace();
}
double RelativePositionVariance(const State& st, int64_t a, int64_t b) {
  return RelativeVariance(st, a, b, 3);
}

TEST(MsckfUpdater, UpdateIsConsistentMonteCarlo) {
  // Estimate = truth [+] (-e), e ~ N(0, P); noisy tracks from the truth. After the update the
  // NEES of the whole state (IMU 15 + extrinsics 6 + td 1 + clones 6N) must stay ~dim, the
  // per-feature gate must reject ~5% of the (inlier) tracks, and td's variance must shrink
  // although no Jacobian has a td column (it is updated through the clones, eq. 37).
  sim::SimRng rng = testing::TestRng(26);
  const int trials = 40, n_clones = 8;
  double nees_before = 0.0, nees_after = 0.0;
  int64_t tracks_total = 0, gated = 0;
  double td_var_ratio = 0.0, clone_trace_ratio = 0.0, rot_ratio = 0.0;
  int dim = 0;
  for (int trial = 0; trial < trials; ++trial) {
    Scene s = MakeScene(n_clones, 30, &rng);
    State& st = *s.state;
    PerturbEstimate(&st, &rng);
    dim = st.dim();
    const Eigen::VectorXd e0 = ErrorVector(s);
    nees_before += e0.dot(st.covariance().ldlt().solve(e0));
    const double td_var0 = st.Covariance(st.td())(0, 0);
    const double trace0 = RelativePositionVariance(st, s.keys.front(), s.keys.back());
    const double rot0 = RelativeVariance(st, s.keys.front(), s.keys.back(), 0);

    MsckfOptions o;
    o.pixel_sigma_px = 1.0;
    MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
    const MsckfUpdateResult res = up.Update(&st, Observe(s, 1.0, &rng));
    ASSERT_TRUE(res.updated) << res.counts.Summary();
    tracks_total += res.counts.tracks;
    gated += res.counts.gated;
    // Occasional triangulation rejections (a 1 px noise draw at low parallax) are fine.
    EXPECT_LE(res.counts.too_short + res.counts.triangulation_failed + res.counts.projection_failed,
              2) << res.counts.Summary();
    EXPECT_LE(res.rows, 6 * n_clones + 6);  // compressed to the number of columns

    const Eigen::VectorXd e1 = ErrorVector(s);
    nees_after += e1.dot(st.covariance().ldlt().solve(e1));
    td_var_ratio += st.Covariance(st.td())(0, 0) / td_var0;
    const double trace1 = RelativePositionVariance(st, s.keys.front(), s.keys.back());
    rot_ratio += RelativeVariance(st, s.keys.front(), s.keys.back(), 0) / rot0;
    clone_trace_ratio += trace1 / trace0;
  }
  nees_before /= trials;
  nees_after /= trials;
  td_var_ratio /= trials;
  clone_trace_ratio /= trials;
  rot_ratio /= trials;
  std::printf("nees/dim before %.3f after %.3f, gate rate %.4f, relative position var ratio %.3f, relative rotation var ratio %.3f, td var ratio %.4f\n", nees_before / dim, nees_after / dim, static_cast<double>(gated) / tracks_total, clone_trace_ratio, rot_ratio, td_var_ratio);
  const double gate_rate = static_cast<double>(gated) / tracks_total;
  EXPECT_NEAR(nees_before / dim, 1.0, 0.25) << "nees before " << nees_before << " dim " << dim;
  EXPECT_NEAR(nees_after / dim, 1.0, 0.25) << "nees after " << nees_after << " dim " << dim;
  EXPECT_GT(gate_rate, 0.01);
  EXPECT_LT(gate_rate, 0.10);
  EXPECT_LT(td_var_ratio, 0.5);
  EXPECT_LT(clone_trace_ratio, 0.95);
  EXPECT_LT(rot_ratio, 0.5);  // the relative motion is what vision observes
  RecordProperty("nees_after_per_dim", std::to_string(nees_after / dim));
  RecordProperty("gate_rate", std::to_string(gate_rate));
  RecordProperty("relative_position_variance_ratio", std::to_string(clone_trace_ratio));
  RecordProperty("td_variance_ratio", std::to_string(td_var_ratio));
}

// Squared error of what vision observes: each clone's position and attitude relative to
// the first clone (truth minus estimate), in m^2 + rad^2.
double RelativeError(const Scene& s) {
  const State& st = *s.state;
  const PoseVariable* c0 = st.clone(s.keys.front());
  double sum = 0.0;
  for (size_t k = 1; k < s.keys.size(); ++k) {
    const PoseVariable* c = st.clone(s.keys[k]);
    const Eigen::Vector3d dp_true = s.truth[k].p_G_I - s.truth[0].p_G_I;
    const Eigen::Vector3d dp_est = c->p_G_I() - c0->p_G_I();
    const Eigen::Quaterniond dq_true = s.truth[0].q_G_I.conjugate() * s.truth[k].q_G_I;
    const Eigen::Quaterniond dq_est = c0->q_G_I().conjugate() * c->q_G_I();
    sum += (dp_true - dp_est).squaredNorm() + so3::LogQuat(dq_true * dq_est.conjugate()).squaredNorm();
  }
  return sum;
}

TEST(MsckfUpdater, IteratedUpdateFixesLinearisationErrorOfLargePriorErrors) {
  // Estimate = truth [+] (-4 e), e ~ N(0, P): errors four prior sigmas (the Monte Carlo's first
  // update sees velocity errors of 0.5 m/s, decimetres over the window), 0.05 px noise and no
  // gate, so the result is dominated by the linearisation. The plain EKF update, linearised
  // at the wrong poses and triangulated features, leaves a large error; the iterated update
  // (Gauss-Newton on prior + tracks) converges and leaves a smaller one (measured -30%).
  sim::SimRng rng = testing::TestRng(31);
  const int trials = 8;
  double plain = 0.0, iterated = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    const uint64_t seed = rng.Index(uint64_t{1} << 32);
    double err[2];
    for (int pass = 0; pass < 2; ++pass) {
      sim::SimRng r = testing::TestRng(seed);
      Scene s = MakeScene(8, 30, &r);
      State& st = *s.state;
      const Eigen::VectorXd w = testing::NormalVector(&r, st.dim());
      const Eigen::LLT<Eigen::MatrixXd> llt(st.covariance());
      Eigen::VectorXd e = llt.matrixL() * w;
      e *= 4.0;
      for (Variable* v : st.estimated_variables()) {
        v->BoxPlus(-e.segment(v->id(), v->size()));
        v->SaveFirstEstimate();
      }
      MsckfOptions o;
      o.pixel_sigma_px = 0.05;
      o.enable_gating = false;
      o.triangulation.max_reprojection_error = 1.0;
      MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
      MsckfIterationOptions it;
      it.max_iterations = pass == 0 ? 1 : 10;
      const MsckfUpdateResult res = up.Update(&st, Observe(s, 0.05, &r), it);
      ASSERT_TRUE(res.updated) << res.counts.Summary();
      if (pass == 1) {
        EXPECT_GT(res.iterations, 1);
        EXPECT_LT(res.iterations, 10) << "not converged, last step " << res.last_step;
        EXPECT_LT(res.last_step, it.tolerance_sigma);
      } else {
        EXPECT_EQ(res.iterations, 1);
      }
      err[pass] = RelativeError(s);
    }
    plain += err[0] / trials;
    iterated += err[1] / trials;
  }
  std::printf("relative clone error after the update (mean of %d): plain %.3g, iterated %.3g\n",
              trials, plain, iterated);
  EXPECT_LT(iterated, 0.8 * plain);  // measured 0.0048 vs 0.0069
}

TEST(MsckfUpdater, OneIterationIsThePlainUpdateAndSmallCorrectionsStayPlain) {
  sim::SimRng rng = testing::TestRng(32);
  Scene a = MakeScene(6, 20, &rng);
  sim::SimRng rng2 = testing::TestRng(32);
  Scene b = MakeScene(6, 20, &rng2);
  PerturbEstimate(a.state.get(), &rng);
  PerturbEstimate(b.state.get(), &rng2);
  const std::vector<MsckfTrack> tracks = Observe(a, 0.5, &rng);
  MsckfOptions o;
  o.pixel_sigma_px = 0.5;
  MsckfUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  const MsckfUpdateResult ra = up.Update(a.state.get(), tracks);
  MsckfIterationOptions it;
  it.max_iterations = 5;
  it.min_correction_sigma = 1e6;  // never large enough: the plain FEJ update
  const MsckfUpdateResult rb = up.Update(b.state.get(), tracks, it);
  ASSERT_TRUE(ra.updated && rb.updated);
  EXPECT_EQ(ra.iterations, 1);
  EXPECT_EQ(rb.iterations, 1);
  EXPECT_GT(rb.last_step, 0.0);
  // Same update (the values are only restored, with a renormalised quaternion, in between).
  EXPECT_LT((ErrorVector(a) - ErrorVector(b)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((a.state->covariance() - b.state->covariance()).cwiseAbs().maxCoeff(), 1e-12);
  MsckfIterationOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(up.Update(a.state.get(), tracks, bad), InputError);
  bad.max_iterations = 2;
  bad.tolerance_sigma = 0.0;
  EXPECT_NE(bad.validate().find("tolerance_sigma"), std::string::npos);
}

}  // namespace
}  // namespace tdvio

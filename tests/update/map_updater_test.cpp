#include "update/map_updater.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "filter/synthetic_motion.h"
#include "math/so3.h"
#include "propagation/propagator.h"
#include "sim/sim_config.h"
#include "state/state_helper.h"
#include "test_support/numeric_diff.h"

namespace tdvio {
namespace {

MapPredictionInput Input(bool board) {
  MapPredictionInput in;
  in.q_G_I = so3::ExpQuat(Eigen::Vector3d(0.2, -0.4, 0.9));
  in.p_G_I = Eigen::Vector3d(0.5, -1.0, 1.2);
  in.v_G_I = Eigen::Vector3d(0.8, -0.3, 0.2);
  in.w_I_rad_s = Eigen::Vector3d(0.5, -1.2, 2.0);
  in.q_C_I = so3::ExpQuat(Eigen::Vector3d(1.5, 0.1, -0.2));
  in.p_C_I = Eigen::Vector3d(0.05, -0.03, 0.1);
  in.board = board;
  in.R_G_B = so3::Exp(Eigen::Vector3d(0.3, 0.2, -1.0));
  return in;
}

// A landmark at p_C in front of the camera, expressed in G (or B).
Eigen::Vector3d LandmarkFromCamera(const MapPredictionInput& in, const Eigen::Vector3d& p_C) {
  const Eigen::Vector3d p_I = in.q_C_I.conjugate() * (p_C - in.p_C_I);
  const Eigen::Vector3d p_G = in.q_G_I * p_I + in.p_G_I;
  return in.board ? Eigen::Vector3d(in.R_G_B.transpose() * p_G) : p_G;
}

void CheckJacobians(bool board) {
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  const MapPredictionInput in = Input(board);
  const Eigen::Vector3d p_m = LandmarkFromCamera(in, Eigen::Vector3d(0.7, -0.4, 3.0));
  Eigen::Vector2d z;
  MapPointJacobians J;
  ASSERT_TRUE(PredictMapObservation(in, p_m, cam, 0.05, &z, &J));
  const double eps = 1e-6;
  auto zof = [&](const MapPredictionInput& x) {
    Eigen::Vector2d zz;
    EXPECT_TRUE(PredictMapObservation(x, p_m, cam, 0.05, &zz));
    return zz;
  };
  // Each block: the input with one member perturbed (left perturbations for rotations).
  auto numeric = [&](void (*perturb)(MapPredictionInput*, const Eigen::Vector3d&), int n) {
    return testing::NumericJacobian(
        zof, in, n,
        [perturb](MapPredictionInput x, const Eigen::VectorXd& d) {
          Eigen::Vector3d e = Eigen::Vector3d::Zero();
          e.head(d.size()) = d;
          perturb(&x, e);
          return x;
        },
        eps);
  };
  const Eigen::MatrixXd n_theta = numeric(
      [](MapPredictionInput* x, const Eigen::Vector3d& e) { x->q_G_I = LeftPerturb(x->q_G_I, e); }, 3);
  const Eigen::MatrixXd n_p =
      numeric([](MapPredictionInput* x, const Eigen::Vector3d& e) { x->p_G_I += e; }, 3);
  const Eigen::MatrixXd n_phi = numeric(
      [](MapPredictionInput* x, const Eigen::Vector3d& e) { x->q_C_I = LeftPerturb(x->q_C_I, e); }, 3);
  const Eigen::MatrixXd n_pc =
      numeric([](MapPredictionInput* x, const Eigen::Vector3d& e) { x->p_C_I += e; }, 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((J.dz_dtheta_G.col(i) - n_theta.col(i)).norm(), 1e-5)
        << "theta " << i << ": " << testing::CompareJacobians(J.dz_dtheta_G, n_theta);
    EXPECT_LT((J.dz_dp_G_I.col(i) - n_p.col(i)).norm(), 1e-5)
        << "p " << i << ": " << testing::CompareJacobians(J.dz_dp_G_I, n_p);
    EXPECT_LT((J.dz_dphi_C.col(i) - n_phi.col(i)).norm(), 1e-5)
        << "phi " << i << ": " << testing::CompareJacobians(J.dz_dphi_C, n_phi);
    EXPECT_LT((J.dz_dp_C_I.col(i) - n_pc.col(i)).norm(), 1e-5)
        << "pc " << i << ": " << testing::CompareJacobians(J.dz_dp_C_I, n_pc);
  }
  if (board) {
    // R_G_B's error about G's x and y (the two columns of dz_dboard).
    const Eigen::MatrixXd n_board = numeric(
        [](MapPredictionInput* x, const Eigen::Vector3d& e) { x->R_G_B = so3::Exp(e) * x->R_G_B; }, 2);
    for (int i = 0; i < 2; ++i) {
      EXPECT_LT((J.dz_dboard.col(i) - n_board.col(i)).norm(), 1e-5)
          << "board " << i << ": " << testing::CompareJacobians(J.dz_dboard, n_board);
    }
  }
  EXPECT_GT(J.dz_dtheta_G.norm(), 1.0);  // the checks above are not vacuous
}

TEST(MapUpdater, JacobiansMatchCentralDifferencesWorld) { CheckJacobians(false); }
TEST(MapUpdater, JacobiansMatchCentralDifferencesBoard) { CheckJacobians(true); }

// H_td against central differences of the full measurement function: the pose propagated
// with the IMU to t_cam + td, then projected (eq. 26).
TEST(MapUpdater, TdJacobianMatchesPropagatedMeasurement) {
  const testing_motion::Motion m;
  ImuBuffer buf;
  for (const ImuSample& s : testing_motion::MakeImu(m, 0, SecondsToNs(3.0), 5000000)) buf.Add(s);
  ImuNoise n;
  n.gyro_noise_density = n.gyro_random_walk = n.accel_noise_density = n.accel_random_walk = 1e-3;
  n.rate_hz = 200;
  Propagator prop(PropagatorOptions(), n);
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  const int64_t t_state = SecondsToNs(1.0), t_cam = SecondsToNs(1.5) + 4321;
  const double td = 0.0317;
  ImuStateValue x0 = m.State(t_state);
  x0.bg_rad_s = Eigen::Vector3d(0.02, -0.01, 0.0);
  auto predict = [&](double tdv, MapPointJacobians* J, const Eigen::Vector3d& p_m) {
    ImuStateValue x;
    const PropagationResult r = prop.PredictValue(buf, x0, t_state, t_cam + SecondsToNs(tdv), &x);
    EXPECT_TRUE(r.ok);
    MapPredictionInput in = Input(false);
    in.q_G_I = x.q_G_I;
    in.p_G_I = x.p_G_I;
    in.v_G_I = x.v_G_I;
    in.w_I_rad_s = r.w_I_rad_s;
    Eigen::Vector2d z;
    EXPECT_TRUE(PredictMapObservation(in, p_m, cam, 0.05, &z, J));
    return z;
  };
  // Landmark in front of the camera at the nominal time.
  ImuStateValue xn;
  ASSERT_TRUE(prop.PredictValue(buf, x0, t_state, t_cam + SecondsToNs(td), &xn).ok);
  MapPredictionInput in0 = Input(false);
  in0.q_G_I = xn.q_G_I;
  in0.p_G_I = xn.p_G_I;
  for (const Eigen::Vector3d& p_C : {Eigen::Vector3d(0.5, 0.3, 2.0), Eigen::Vector3d(-1.0, 0.6, 6.0)}) {
    const Eigen::Vector3d p_m = LandmarkFromCamera(in0, p_C);
    MapPointJacobians J;
    predict(td, &J, p_m);
    const Eigen::Vector2d num =
        testing::NumericDerivative([&](double tdv) { return predict(tdv, nullptr, p_m); }, td, 1e-4);
    EXPECT_GT(num.norm(), 10.0);  // pixels per second: td matters here
    EXPECT_LT((J.dz_dtd - num).norm(), 2e-3 * num.norm()) << J.dz_dtd.transpose() << " vs " << num.transpose();
  }
}

struct Fixture {
  std::unique_ptr<State> st;
  MapPredictionInput in = Input(false);
  std::vector<Landmark> lms;
  CameraFrame frame;
  CameraModel cam{sim::CameraSimConfig::EurocIntrinsics()};
};

Fixture MakeFixture(int n_landmarks, bool with_td = true) {
  Fixture f;
  ImuStateValue x;
  x.q_G_I = f.in.q_G_I;
  x.p_G_I = f.in.p_G_I;
  x.v_G_I = f.in.v_G_I;
  f.st = std::make_unique<State>(x, f.in.q_C_I, f.in.p_C_I, 0.01, 0);
  StateHelper::AddToCovariance(f.st.get(), &f.st->imu(), 1e-4 * Eigen::MatrixXd::Identity(15, 15));
  StateHelper::AddToCovariance(f.st.get(), &f.st->extrinsics(), 1e-4 * Eigen::MatrixXd::Identity(6, 6));
  if (with_td) StateHelper::AddToCovariance(f.st.get(), &f.st->td(), 1e-4 * Eigen::MatrixXd::Identity(1, 1));
  for (int i = 0; i < n_landmarks; ++i) {
    const Eigen::Vector3d p_C(-1.0 + 0.3 * (i % 7), -0.6 + 0.2 * (i / 7 % 6), 3.0 + 0.1 * i);
    f.lms.push_back({100 + i, LandmarkFromCamera(f.in, p_C)});
    Eigen::Vector2d z;
    PredictMapObservation(f.in, f.lms.back().p_m, f.cam, 0.05, &z);
    f.frame.features.push_back({100 + i, z + Eigen::Vector2d(0.3, -0.2)});
  }
  return f;
}

TEST(MapUpdater, LinearizeCountsRejectionsAndGates) {
  Fixture f = MakeFixture(6);
  MapUpdaterOptions o;
  MapUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  // A landmark behind the camera.
  f.lms.push_back({7, LandmarkFromCamera(f.in, Eigen::Vector3d(0.1, 0.1, -2.0))});
  up.SetLandmarks(f.lms, LandmarkFrame::kWorld);
  f.frame.features.push_back({7, Eigen::Vector2d(300, 200)});
  f.frame.features.push_back({999, Eigen::Vector2d(300, 200)});           // unknown
  f.frame.features.push_back({101, Eigen::Vector2d(std::nan(""), 200)});  // NaN
  f.frame.features[2].uv_px += Eigen::Vector2d(80, 0);                    // outlier
  const MapLinearization lin = up.Linearize(f.st.get(), f.frame, f.in.w_I_rad_s);
  EXPECT_EQ(lin.counts.used, 5);
  EXPECT_EQ(lin.counts.gated, 1);
  EXPECT_EQ(lin.counts.behind_camera, 1);
  EXPECT_EQ(lin.counts.unknown_landmark, 1);
  EXPECT_EQ(lin.counts.non_finite, 1);
  ASSERT_EQ(lin.r.size(), 10);
  EXPECT_NEAR(lin.r(0), 0.3, 1e-9);   // r = z - h(x)
  EXPECT_NEAR(lin.r(1), -0.2, 1e-9);
  ASSERT_EQ(lin.vars.size(), 3u);
  EXPECT_EQ(lin.H.cols(), 22);
  EXPECT_LT((lin.R - Eigen::MatrixXd::Identity(10, 10)).norm(), 1e-15);
  EXPECT_THROW(up.SetLandmarks({{1, Eigen::Vector3d::Zero()}, {1, Eigen::Vector3d::Ones()}},
                               LandmarkFrame::kWorld),
               InputError);
}

TEST(MapUpdater, TimestampJitterAddsSharedTdTerm) {
  Fixture f = MakeFixture(3);
  MapUpdaterOptions o;
  o.timestamp_jitter_sigma_s = 0.002;
  MapUpdater up(o, sim::CameraSimConfig::EurocIntrinsics());
  up.SetLandmarks(f.lms, LandmarkFrame::kWorld);
  const MapLinearization lin = up.Linearize(f.st.get(), f.frame, f.in.w_I_rad_s);
  ASSERT_EQ(lin.r.size(), 6);
  const Eigen::VectorXd htd = lin.H.col(21);  // td column (imu 15, extrinsics 6, td)
  const Eigen::MatrixXd expect = Eigen::MatrixXd::Identity(6, 6) + 4e-6 * htd * htd.transpose();
  EXPECT_LT((lin.R - expect).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(htd.norm(), 1.0);
}

// Without td in the state (a td correction only shows after re-propagation to t + td).
TEST(MapUpdater, UpdateReducesResidual) {
  Fixture f = MakeFixture(20, false);
  MapUpdater up(MapUpdaterOptions(), sim::CameraSimConfig::EurocIntrinsics());
  up.SetLandmarks(f.lms, LandmarkFrame::kWorld);
  // Perturb the state, then update with perfect observations.
  for (auto& o : f.frame.features) o.uv_px -= Eigen::Vector2d(0.3, -0.2);
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(15);
  dx << 0.005, -0.004, 0.003, 0.01, -0.02, 0.01, 0, 0, 0, 0, 0, 0, 0, 0, 0;
  f.st->imu().BoxPlus(dx);
  MapLinearization lin = up.Linearize(f.st.get(), f.frame, f.in.w_I_rad_s);
  const double r0 = lin.r.norm();
  StateHelper::EkfUpdate(f.st.get(), lin.vars, lin.H, lin.r, lin.R);
  EXPECT_EQ(lin.H.cols(), 21);
  lin = up.Linearize(f.st.get(), f.frame, f.in.w_I_rad_s);
  EXPECT_EQ(lin.counts.used, 20);
  EXPECT_LT(lin.r.norm(), 0.2 * r0);
}

TEST(MapUpdater, CompressionGivesTheSameUpdate) {
  Fixture a = MakeFixture(30), b = MakeFixture(30);
  MapUpdater up(MapUpdaterOptions(), sim::CameraSimConfig::EurocIntrinsics());
  up.SetLandmarks(a.lms, LandmarkFrame::kWorld);
  MapLinearization la = up.Linearize(a.st.get(), a.frame, a.in.w_I_rad_s);
  MapLinearization lb = up.Linearize(b.st.get(), b.frame, b.in.w_I_rad_s);
  ASSERT_TRUE(up.Compress(&lb));
  EXPECT_EQ(lb.r.size(), 22);
  StateHelper::EkfUpdate(a.st.get(), la.vars, la.H, la.r, la.R);
  StateHelper::EkfUpdate(b.st.get(), lb.vars, lb.H, lb.r, lb.R);
  EXPECT_LT((a.st->covariance() - b.st->covariance()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(ImuStateValue::BoxMinus(a.st->imu().value(), b.st->imu().value()).norm(), 1e-12);
  EXPECT_NEAR(a.st->td().td_s(), b.st->td().td_s(), 1e-14);
  // With timestamp jitter R is not white: no compression.
  MapUpdaterOptions o;
  o.timestamp_jitter_sigma_s = 1e-3;
  MapUpdater upj(o, sim::CameraSimConfig::EurocIntrinsics());
  upj.SetLandmarks(a.lms, LandmarkFrame::kWorld);
  MapLinearization lj = upj.Linearize(a.st.get(), a.frame, a.in.w_I_rad_s);
  EXPECT_FALSE(upj.Compress(&lj));
}

}  // namespace
}  // namespace tdvio

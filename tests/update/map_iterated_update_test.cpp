// The map mode's iterated update (update/map_iterated_update.h; docs/math/map_update.md,
// "Iterated update"): the Jacobian at a shifted iterate against central differences of the
// whole measurement function (the IMU state moved along the IMU data to t_cam + td, then
// projected), and the iteration's answer from a td 150 ms off on noise-free observations,
// where a single linearisation is far off.
#include "update/map_iterated_update.h"

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"
#include "filter/synthetic_motion.h"
#include "math/so3.h"
#include "propagation/propagator.h"
#include "sim/sim_config.h"
#include "state/state_helper.h"
#include "update/map_updater.h"

namespace tdvio {
namespace {

constexpr int64_t kTs = 1500000000;  // the state's time t_cam + td_0 [ns]

struct Scene {
  testing_motion::Motion motion;
  ImuBuffer imu;
  std::unique_ptr<Propagator> prop;
  CameraIntrinsics intrinsics = sim::CameraSimConfig::EurocIntrinsics();
  Eigen::Quaterniond q_C_I = so3::ExpQuat(Eigen::Vector3d(1.5, 0.1, -0.2));
  Eigen::Vector3d p_C_I = Eigen::Vector3d(0.05, -0.03, 0.1);
  std::vector<Landmark> landmarks;
};

Scene MakeScene() {
  Scene s;
  for (const ImuSample& x : testing_motion::MakeImu(s.motion, 0, SecondsToNs(3.0), 5000000)) {
    s.imu.Add(x);
  }
  ImuNoise n;
  n.gyro_noise_density = n.gyro_random_walk = n.accel_noise_density = n.accel_random_walk = 1e-3;
  n.rate_hz = 200;
  s.prop = std::make_unique<Propagator>(PropagatorOptions(), n);
  // Landmarks in front of the camera at kTs, 2-8 m away.
  const Eigen::Matrix3d R_G_C =
      s.motion.R_G_I(1e-9 * kTs) * s.q_C_I.conjugate().toRotationMatrix();
  const Eigen::Vector3d p_G_C = s.motion.p(1e-9 * kTs) - R_G_C * s.p_C_I;
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector3d p_C(-1.2 + 0.4 * (i % 4), -0.8 + 0.5 * (i / 4), 2.0 + 0.5 * i);
    s.landmarks.push_back({i, R_G_C * p_C + p_G_C});
  }
  return s;
}

// A state at kTs with the given IMU value, extrinsics, td and a covariance.
std::unique_ptr<State> MakeState(const Scene& s, const ImuStateValue& x, double td_s,
                                 double td_sigma_s) {
  auto st = std::make_unique<State>(x, s.q_C_I, s.p_C_I, td_s, kTs);
  Eigen::Matrix<double, 15, 1> sig;
  sig << Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Constant(0.02),
      Eigen::Vector3d::Constant(0.1), Eigen::Vector3d::Constant(0.01),
      Eigen::Vector3d::Constant(0.05);
  StateHelper::AddToCovariance(st.get(), &st->imu(), sig.array().square().matrix().asDiagonal());
  StateHelper::AddToCovariance(st.get(), &st->extrinsics(),
                               1e-4 * Eigen::MatrixXd::Identity(6, 6));
  StateHelper::AddToCovariance(st.get(), &st->td(),
                               Eigen::MatrixXd::Constant(1, 1, td_sigma_s * td_sigma_s));
  return st;
}

// The observations of the landmarks at IMU time t_ns (exact pixels).
CameraFrame Observe(const Scene& s, int64_t t_ns) {
  const double t = 1e-9 * t_ns;
  MapPredictionInput in;
  in.q_G_I = Eigen::Quaterniond(s.motion.R_G_I(t));
  in.p_G_I = s.motion.p(t);
  in.q_C_I = s.q_C_I;
  in.p_C_I = s.p_C_I;
  const CameraModel cam(s.intrinsics);
  CameraFrame f;
  for (const Landmark& l : s.landmarks) {
    Eigen::Vector2d z;
    EXPECT_TRUE(PredictMapObservation(in, l.p_m, cam, 0.05, &z));
    f.features.push_back({l.id, z});
  }
  return f;
}

TEST(MapIteratedUpdate, JacobianAtAShiftedIterateMatchesCentralDifferences) {
  const Scene s = MakeScene();
  ImuStateValue x = s.motion.State(kTs);
  x.bg_rad_s = Eigen::Vector3d(0.01, -0.02, 0.005);
  std::unique_ptr<State> st = MakeState(s, x, 0.0, 0.05);
  MapUpdaterOptions uo;
  MapUpdater up(MapUpdaterOptions(), s.intrinsics);
  up.SetLandmarks(s.landmarks, LandmarkFrame::kWorld);
  const CameraFrame frame = Observe(s, kTs - SecondsToNs(0.06));
  const Eigen::Vector3d w_I = s.motion.w_I(1e-9 * kTs) - x.bg_rad_s;
  const MapLinearization lin0 = up.Linearize(st.get(), frame, w_I);
  ASSERT_EQ(lin0.vars.size(), 3u);
  const int n = 15 + 6 + 1;
  // An iterate 40 ms back in td, with attitude, position, velocity and extrinsic offsets.
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(n);
  dx.segment<3>(0) << 1e-4, -5e-5, 2e-4;
  dx.segment<3>(3) << 0.03, -0.02, 0.01;
  dx.segment<3>(6) << -0.1, 0.05, 0.02;
  dx.segment<3>(15) << 4e-5, -3e-5, 2e-5;
  dx.segment<3>(18) << 0.002, 0.001, -0.003;
  dx(21) = -0.04;
  // The residual at x0 [+] e, through the iterate's linearisation point.
  auto residual = [&](const Eigen::VectorXd& e) {
    MapLinearizationPoint at;
    std::string why;
    EXPECT_TRUE(IteratePoint(*st, lin0.vars, up, e, 0, w_I, s.imu, *s.prop, &at, &why)) << why;
    return up.Linearize(st.get(), frame, at, false).r;
  };
  MapLinearizationPoint at;
  std::string why;
  ASSERT_TRUE(IteratePoint(*st, lin0.vars, up, dx, 0, w_I, s.imu, *s.prop, &at, &why)) << why;
  EXPECT_TRUE(at.shifted);
  const MapLinearization lin = up.Linearize(st.get(), frame, at, false);
  ASSERT_EQ(lin.H.cols(), n);
  ASSERT_EQ(lin.H.rows(), 2 * static_cast<int>(s.landmarks.size()));
  // d r / d dx at dx (r = z - h: the measurement Jacobian is -d r/d dx). The IMU and
  // extrinsic rotations compose to first order only (x0 [+] (dx + e) vs (x0 [+] dx) [+] e),
  // so the iterate's rotations are small; its td (40 ms), position, velocity and lever-arm
  // offsets are not.
  const double eps = 1e-6;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd ep = dx, em = dx;
    ep(k) += eps;
    em(k) -= eps;
    const Eigen::VectorXd num = -(residual(ep) - residual(em)) / (2 * eps);
    const double scale = std::max(1.0, num.norm());
    EXPECT_LT((lin.H.col(k) - num).norm(), 1e-3 * scale)
        << "column " << k << ": " << lin.H.col(k).transpose() << " vs " << num.transpose();
  }
  EXPECT_GT(lin.H.col(21).norm(), 10.0);  // pixels per second: td matters here
}

// Noise-free observations taken 150 ms before the state's time; td starts at 0 with a 50 ms
// prior. One frame does not separate td from the pose (the prior splits the move between
// them), so the test is the objective itself: the iterated update ends at its minimum (the
// MAP of prior and frame: zero gradient), where the single linearisation does not.
TEST(MapIteratedUpdate, EndsAtTheMinimumOfPriorPlusObservations) {
  const Scene s = MakeScene();
  const ImuStateValue x = s.motion.State(kTs);
  const CameraFrame frame = Observe(s, kTs - SecondsToNs(0.15));
  MapUpdaterOptions uo;
  uo.gating_probability = 1.0;
  uo.pixel_sigma_px = 0.5;
  MapUpdater up(uo, s.intrinsics);
  up.SetLandmarks(s.landmarks, LandmarkFrame::kWorld);
  const Eigen::Vector3d w_I = s.motion.w_I(1e-9 * kTs);
  std::unique_ptr<State> st = MakeState(s, x, 0.0, 0.05);
  const MapLinearization lin0 = up.Linearize(st.get(), frame, w_I);
  const std::vector<const Variable*> cvars(lin0.vars.begin(), lin0.vars.end());
  const Eigen::MatrixXd P = st->Covariance(cvars);
  // The objective and its gradient at x0 [+] dx, from the measurement function itself.
  auto objective = [&](const Eigen::VectorXd& dx, Eigen::VectorXd* gradient) {
    MapLinearizationPoint at;
    std::string why;
    EXPECT_TRUE(IteratePoint(*st, lin0.vars, up, dx, 0, w_I, s.imu, *s.prop, &at, &why)) << why;
    const MapLinearization l = up.Linearize(st.get(), frame, at, false);
    const Eigen::VectorXd Pinv_dx = P.ldlt().solve(dx);
    const double sigma2 = uo.pixel_sigma_px * uo.pixel_sigma_px;
    if (gradient) *gradient = Pinv_dx - l.H.transpose() * l.r / sigma2;
    return dx.dot(Pinv_dx) + l.r.squaredNorm() / sigma2;
  };
  auto solve = [&](int iterations, MapIterationResult* r) {
    MapIterationOptions io;
    io.max_iterations = iterations;
    *r = IterateMapUpdate(st.get(), {{frame, 0}}, up, lin0, w_I, s.imu, *s.prop, io);
    // The update's correction: K (r + H dx) from the prior, with the last linearisation.
    const Eigen::MatrixXd S = r->lin.H * P * r->lin.H.transpose() + r->lin.R;
    return Eigen::VectorXd(P * r->lin.H.transpose() * S.ldlt().solve(r->lin.r));
  };
  MapIterationResult plain, iterated;
  const Eigen::VectorXd dx_plain = solve(1, &plain);
  const Eigen::VectorXd dx_iter = solve(10, &iterated);
  EXPECT_EQ(plain.iterations, 1);
  EXPECT_TRUE(iterated.converged) << iterated.why;
  EXPECT_GT(iterated.iterations, 2);
  Eigen::VectorXd g_plain, g_iter;
  const double J_plain = objective(dx_plain, &g_plain);
  const double J_iter = objective(dx_iter, &g_iter);
  // Scale of the gradient: the prior's curvature times the move.
  const double scale = P.ldlt().solve(dx_iter).norm();
  EXPECT_LT(g_iter.norm(), 1e-3 * scale) << "iterated gradient " << g_iter.transpose();
  EXPECT_GT(g_plain.norm(), 0.1 * scale) << "plain gradient " << g_plain.transpose();
  EXPECT_LT(J_iter, 0.5 * J_plain) << "objective plain " << J_plain << ", iterated " << J_iter;
  // td moved most of the 150 ms, the pose the rest (within their priors).
  EXPECT_LT(dx_iter(21), -0.09);
}

}  // namespace
}  // namespace tdvio

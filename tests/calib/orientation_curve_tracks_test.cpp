// The tracks source curve of TD-ICP: the two-view rotation on synthetic bearings (exact
// without noise, under translation and under pure rotation; errors within their covariance
// with noise), the chained curve against a simulated run's truth, and TD-ICP from tracks.
#include "calib/orientation_curve_tracks.h"
#include "calib/two_view_rotation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/constants.h"
#include "tdvio/io/dataset.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

constexpr double kFocal = 458.0;

// Points in front of C1 (depths 2-8 m, within a 90 deg field of view), their bearings in
// C1 and in C2 = (R_C1_C2, p_C1_C2), with pixel noise sigma_px on each.
struct Pair {
  std::vector<Eigen::Vector3d> f1, f2;
};
Pair MakePair(const Eigen::Matrix3d& R_C1_C2, const Eigen::Vector3d& p_C1_C2, int n,
              double sigma_px, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.8, 0.8), depth(2.0, 8.0);
  std::normal_distribution<double> noise(0.0, sigma_px / kFocal);
  Pair p;
  while (static_cast<int>(p.f1.size()) < n) {
    const Eigen::Vector3d x1 = Eigen::Vector3d(u(rng), u(rng), 1.0) * depth(rng);
    const Eigen::Vector3d x2 = R_C1_C2.transpose() * (x1 - p_C1_C2);
    if (x2.z() < 0.5) continue;
    auto noisy = [&](const Eigen::Vector3d& x) {
      const Eigen::Vector2d xn = x.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
      return xn.homogeneous().normalized().eval();
    };
    p.f1.push_back(noisy(x1));
    p.f2.push_back(noisy(x2));
  }
  return p;
}

double ErrorRad(const TwoViewRotation& r, const Eigen::Matrix3d& R_C1_C2) {
  return so3::Log(R_C1_C2.transpose() * r.q_C1_C2.toRotationMatrix()).norm();
}

TEST(TwoViewRotation, ExactWithoutNoiseUnderTranslation) {
  const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(0.05, -0.12, 0.08));
  TdIcpTracksOptions o;
  o.pixel_sigma_px = 0.5;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.3, 0.05, 0.1), Eigen::Vector3d(0.0, 0.0, 0.4),
                                   Eigen::Vector3d(-0.1, 0.2, -0.05)}) {
    const Pair pair = MakePair(R, p, 60, 0.0, 3);
    const TwoViewRotation r = EstimateTwoViewRotation(pair.f1, pair.f2, kFocal, o);
    ASSERT_TRUE(r.ok) << r.why;
    EXPECT_TRUE(r.essential);  // the translation's flow is many pixels
    EXPECT_LT(ErrorRad(r, R), 1e-6) << p.transpose();
    // The rotation-only fit is biased by that flow: what the essential matrix removes.
    EXPECT_GT(so3::Log(R.transpose() * FitRotationOnly(pair.f1, pair.f2)).norm(), 1e-3);
  }
}

TEST(TwoViewRotation, ExactWithoutNoiseUnderPureRotation) {
  const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(-0.2, 0.1, 0.3));
  const Pair pair = MakePair(R, Eigen::Vector3d::Zero(), 40, 0.0, 4);
  const TwoViewRotation r = EstimateTwoViewRotation(pair.f1, pair.f2, kFocal, TdIcpTracksOptions());
  ASSERT_TRUE(r.ok) << r.why;
  EXPECT_FALSE(r.essential);
  EXPECT_LT(ErrorRad(r, R), 1e-9);
}

TEST(TwoViewRotation, EpipolarAngleIsZeroForAnExactPairAndGrowsOffThePlane) {
  const Eigen::Matrix3d R_C1_C2 = so3::Exp(Eigen::Vector3d(0.1, 0.2, -0.1));
  const Eigen::Vector3d p_C1_C2(0.3, -0.1, 0.2);
  const Pair pair = MakePair(R_C1_C2, p_C1_C2, 5, 0.0, 5);
  const Eigen::Matrix3d R_C2_C1 = R_C1_C2.transpose();
  const Eigen::Vector3d t_C2 = -R_C2_C1 * p_C1_C2;
  for (size_t j = 0; j < pair.f1.size(); ++j) {
    EXPECT_NEAR(EpipolarAngle(R_C2_C1, t_C2, pair.f1[j], pair.f2[j]), 0.0, 1e-12);
    const Eigen::Vector3d n = t_C2.cross(R_C2_C1 * pair.f1[j]).normalized();
    const Eigen::Vector3d off = (pair.f2[j] + 0.01 * n).normalized();
    EXPECT_NEAR(std::abs(EpipolarAngle(R_C2_C1, t_C2, pair.f1[j], off)), 0.01, 1e-3);
  }
}

// With noise, over many pairs: the error's NEES against the reported covariance is about 3
// (the covariance is honest), for both kinds of estimate.
TEST(TwoViewRotation, CovarianceIsHonestWithNoise) {
  TdIcpTracksOptions o;
  o.pixel_sigma_px = 1.0;
  for (const double baseline_m : {0.0, 0.3}) {
    double nees = 0;
    int essential = 0;
    const int trials = 200;
    for (int k = 0; k < trials; ++k) {
      const Eigen::Matrix3d R = so3::Exp(Eigen::Vector3d(0.02 * (k % 7), -0.05, 0.1));
      const Pair pair = MakePair(R, Eigen::Vector3d(baseline_m, 0.1 * baseline_m, 0.0), 40, 1.0,
                                 100 + static_cast<uint64_t>(k));
      const TwoViewRotation r = EstimateTwoViewRotation(pair.f1, pair.f2, kFocal, o);
      ASSERT_TRUE(r.ok) << r.why;
      essential += r.essential ? 1 : 0;
      const Eigen::Vector3d e = so3::Log(R.transpose() * r.q_C1_C2.toRotationMatrix());
      nees += e.dot(r.cov_rad2.ldlt().solve(e));
    }
    nees /= trials;
    if (baseline_m > 0) {
      EXPECT_GT(essential, trials * 9 / 10);
    } else {
      EXPECT_LT(essential, trials / 4);  // a pure rotation: mostly the rotation-only fit
    }
    EXPECT_GT(nees, 1.5) << "baseline " << baseline_m;
    EXPECT_LT(nees, 4.5) << "baseline " << baseline_m;
  }
}

TEST(TwoViewRotation, RefusesTooFewTracks) {
  const Pair pair = MakePair(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, 0, 0), 5, 0.5, 6);
  const TwoViewRotation r = EstimateTwoViewRotation(pair.f1, pair.f2, kFocal, TdIcpTracksOptions());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.why.find("too few"), std::string::npos) << r.why;
}

// A simulated VIO run (qs-vio): the curve's rotation from its first point against the
// truth's, R_G_C(t) = R_G_I(t + td) R_I_C, within 1 deg over the run and within its sigmas.
TEST(TracksCurve, FollowsTheTruthOfASimulatedRun) {
  sim::SimulationConfig c = sim::ScenarioConfig("qs-vio");
  c.time_offset.td0_s = 0.02;
  const sim::SimulatedRun run = sim::Simulate(c, 11);
  const CameraModel camera(run.truth.calib.intrinsics);
  TdIcpTracksOptions o;
  o.pixel_sigma_px = run.truth.pixel_noise_px;
  const TracksCurve t = BuildTracksCurve(camera, run.dataset.frames, o);
  ASSERT_GT(t.frames_used, static_cast<int>(run.dataset.frames.size() * 9 / 10));
  EXPECT_GT(t.steps_essential, t.frames_used / 2);
  const Eigen::Quaterniond q_I_C = run.truth.calib.q_C_I.conjugate();
  auto truth = [&](int64_t t_cam_ns) {
    GroundTruthSample g;
    EXPECT_TRUE(InterpolateGroundTruth(run.dataset.groundtruth,
                                       t_cam_ns + static_cast<int64_t>(std::llround(0.02 * 1e9)), &g));
    return (g.q_G_I * q_I_C).normalized();
  };
  const Eigen::Quaterniond q_G_W = truth(t.curve.front().t_ns);
  double worst_deg = 0, nees = 0;
  for (const OrientationSample& s : t.curve) {
    const Eigen::Quaterniond q_W_C_true = q_G_W.conjugate() * truth(s.t_ns);
    const Eigen::Vector3d e = so3::LogQuat(q_W_C_true.conjugate() * mrp::ToQuaternion(s.rho));
    worst_deg = std::max(worst_deg, e.norm() * kRadToDeg);
    nees += e.dot(s.cov_rad2.ldlt().solve(e));
  }
  nees /= static_cast<double>(t.curve.size());
  EXPECT_LT(worst_deg, 1.5);  // 30 s of chained keyframes
  EXPECT_LT(nees, 9.0);  // the chain's errors are correlated: 3 is the white-noise value
}

// A qs-vio run with true td, the guess 5.2 deg off with td 0, and the tracks source.
struct VioCase {
  explicit VioCase(double td) {
    sim::SimulationConfig c = sim::ScenarioConfig("qs-vio");
    c.time_offset.td0_s = td;
    run = sim::Simulate(c, 12);
    guess = run.truth.calib;
    guess.q_C_I = run.truth.calib.q_C_I * so3::ExpQuat(Eigen::Vector3d(3, -3, 3) * kDegToRad);
    guess.td_s = 0.0;
    options.source = TdIcpSource::kTracks;
    options.tracks.pixel_sigma_px = run.truth.pixel_noise_px;
  }
  TdIcpCalibration Calibrate() const {
    return CalibrateTdIcp(run.dataset, guess, run.truth.noise.gyro_noise_density, options);
  }
  sim::SimulatedRun run;
  CameraImuCalibration guess;
  TdIcpCalibrationOptions options;
};

// TD-ICP from tracks recovers a simulated VIO run's td of either sign and the rotation.
class TdIcpTracks : public ::testing::TestWithParam<double> {};

TEST_P(TdIcpTracks, RecoversTdAndRotation) {
  const double td = GetParam();
  const VioCase v(td);
  const sim::SimulatedRun& run = v.run;
  const TdIcpCalibration r = v.Calibrate();
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.calib.td_s, td, 2e-3);
  EXPECT_LT(so3::LogQuat(r.calib.q_C_I.conjugate() * run.truth.calib.q_C_I).norm() * kRadToDeg, 0.5);
  EXPECT_GT(r.steps_essential, 0);
}

INSTANTIATE_TEST_SUITE_P(Signs, TdIcpTracks, ::testing::Values(0.05, -0.05));

// On that slow, drifting curve eq. 21's alternation with the fit crawls (the rotations
// absorb most of a time shift): the joint refinement is what converges.
TEST(TdIcpTracks, AlternationAloneCrawlsWhereTheJointRefinementConverges) {
  VioCase v(0.05);
  v.options.tdicp.joint_refinement = false;
  const TdIcpCalibration plain = v.Calibrate();
  v.options.tdicp.joint_refinement = true;
  const TdIcpCalibration joint = v.Calibrate();
  ASSERT_TRUE(joint.ok) << joint.message;
  EXPECT_FALSE(plain.ok && std::abs(plain.calib.td_s - 0.05) < 2e-3) << plain.calib.td_s;
  EXPECT_NEAR(joint.calib.td_s, 0.05, 1e-3);
  EXPECT_LT(joint.result.iterations, plain.result.iterations);
}

}  // namespace
}  // namespace tdvio

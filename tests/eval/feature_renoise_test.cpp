// Re-noising recorded feature measurements (eval/feature_renoise.h), against the project's
// own simulator: the same measurement model (pose at t_cam + td, T_C_I, radtan projection),
// so the check must find the simulator's pixel noise and sigma 0 must give back its
// noise-free pixels.
#include "eval/feature_renoise.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "camera/camera_model.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace eval {
namespace {

sim::SimulationConfig ShortQsVio(double pixel_noise_px) {
  sim::SimulationConfig c = sim::ScenarioConfig("qs-vio");  // td 15 ms, landmarks in G
  c.duration_s = 8.0;
  c.camera.pixel_noise_px = pixel_noise_px;
  return c;
}

int64_t CountObservations(const Dataset& ds) {
  int64_t n = 0;
  for (const CameraFrame& f : ds.frames) n += static_cast<int64_t>(f.features.size());
  return n;
}

TEST(CheckFeatureModel, FindsTheSimulatorsPixelNoise) {
  const double sigma = 0.7;
  const sim::SimulatedRun run = sim::Simulate(ShortQsVio(sigma), 3);
  ASSERT_EQ(run.truth.landmark_frame, "world");
  const FeatureModelCheck c =
      CheckFeatureModel(run.dataset, run.truth.calib, run.truth.calib.intrinsics);
  const int64_t n = CountObservations(run.dataset);
  ASSERT_GT(n, 4000);
  EXPECT_EQ(c.observations, n);
  EXPECT_EQ(c.count, n) << c.Summary();
  EXPECT_EQ(c.no_landmark + c.no_groundtruth + c.projection_failed, 0);
  // std of a sample std ~ sigma / sqrt(2n) (~0.7%): 4% is far outside chance.
  EXPECT_NEAR(c.std_px.x(), sigma, 0.04 * sigma) << c.Summary();
  EXPECT_NEAR(c.std_px.y(), sigma, 0.04 * sigma) << c.Summary();
  const double mean_tol = 5.0 * sigma / std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(c.mean_px.x(), 0.0, mean_tol) << c.Summary();
  EXPECT_NEAR(c.mean_px.y(), 0.0, mean_tol) << c.Summary();
  EXPECT_NEAR(c.rms_px, sigma * std::sqrt(2.0), 0.04 * sigma) << c.Summary();
  EXPECT_GT(c.max_px, 2.0 * sigma);
  EXPECT_LT(c.max_px, 8.0 * sigma);
}

// The check is sensitive to the model: the wrong td sign or the wrong extrinsics show up as
// a much larger spread, which is what it is for.
TEST(CheckFeatureModel, AWrongTdSignOrExtrinsicIsSeen) {
  const sim::SimulatedRun run = sim::Simulate(ShortQsVio(0.0), 3);
  CameraImuCalibration wrong_td = run.truth.calib;
  wrong_td.td_s = -wrong_td.td_s;
  const FeatureModelCheck a =
      CheckFeatureModel(run.dataset, wrong_td, run.truth.calib.intrinsics);
  EXPECT_GT(a.rms_px, 1.0) << a.Summary();
  CameraImuCalibration wrong_p = run.truth.calib;
  wrong_p.p_C_I += Eigen::Vector3d(0.05, 0, 0);
  const FeatureModelCheck b = CheckFeatureModel(run.dataset, wrong_p, run.truth.calib.intrinsics);
  EXPECT_GT(b.rms_px, 1.0) << b.Summary();
  const FeatureModelCheck good =
      CheckFeatureModel(run.dataset, run.truth.calib, run.truth.calib.intrinsics);
  EXPECT_LT(good.rms_px, 1e-9) << good.Summary();
}

// Board-frame landmarks: with T_G_B the model matches, without it it does not. At 10 Hz
// every capture falls on a 100 Hz ground-truth sample (exact); at ks-board1's own 15 Hz the
// pose is interpolated between samples: linear p / slerp q costs a few 0.01 px there, the
// cubic default far less.
TEST(CheckFeatureModel, BoardLandmarksNeedTheBoardPose) {
  for (double rate_hz : {10.0, 15.0}) {
    sim::SimulationConfig cfg = sim::ScenarioConfig("ks-board1");
    cfg.duration_s = std::min(cfg.duration_s, 6.0);
    cfg.camera.pixel_noise_px = 0.0;
    cfg.camera.rate_hz = rate_hz;
    const sim::SimulatedRun run = sim::Simulate(cfg, 5);
    ASSERT_EQ(run.truth.landmark_frame, "board");
    ASSERT_FALSE(run.truth.T_G_B.isApprox(Eigen::Isometry3d::Identity()));
    FeatureTruthOptions o;
    o.T_G_B = run.truth.T_G_B;
    const FeatureModelCheck with =
        CheckFeatureModel(run.dataset, run.truth.calib, run.truth.calib.intrinsics, o);
    ASSERT_GT(with.count, 100);
    EXPECT_EQ(with.count, with.observations);
    EXPECT_LT(with.rms_px, rate_hz == 10.0 ? 1e-9 : 2e-3) << rate_hz << " Hz: " << with.Summary();
    o.interpolation = GroundTruthInterpolation::kLinear;
    const FeatureModelCheck linear =
        CheckFeatureModel(run.dataset, run.truth.calib, run.truth.calib.intrinsics, o);
    if (rate_hz == 10.0) {
      EXPECT_LT(linear.rms_px, 1e-9) << linear.Summary();
    } else {
      EXPECT_GT(linear.rms_px, 5.0 * with.rms_px) << linear.Summary();
      EXPECT_LT(linear.rms_px, 0.05) << linear.Summary();
    }
    const FeatureModelCheck without =
        CheckFeatureModel(run.dataset, run.truth.calib, run.truth.calib.intrinsics);
    EXPECT_TRUE(without.count < with.count || without.rms_px > 10.0) << without.Summary();
  }
}

// Cubic interpolation is exact for a trajectory cubic in time (position, and rotation about a
// fixed axis by a cubic angle); linear is not.
TEST(ComputeTruePixels, CubicGroundTruthInterpolationIsExactForCubicMotion) {
  const CameraIntrinsics K = sim::CameraSimConfig::EurocIntrinsics();
  auto pose_at = [](double t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    const double angle = 0.3 * t + 0.8 * t * t - 0.5 * t * t * t;
    T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d(0.2, -0.3, 1.0).normalized()).matrix();
    T.translation() = Eigen::Vector3d(1.0 * t - 2.0 * t * t * t, 0.5 * t * t, 0.3 * t * t * t);
    return T;
  };
  Dataset ds;
  const int64_t t0_ns = 1000000000000LL;
  for (int k = 0; k <= 100; ++k) {  // 100 Hz over 1 s
    GroundTruthSample g;
    g.t_ns = t0_ns + 10000000LL * k;
    const Eigen::Isometry3d T = pose_at(0.01 * k);
    g.p_G_I = T.translation();
    g.q_G_I = Eigen::Quaterniond(T.linear());
    ds.groundtruth.push_back(g);
  }
  CameraImuCalibration calib;
  calib.q_C_I = Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitX()));
  calib.p_C_I = Eigen::Vector3d(0.05, -0.02, 0.01);
  calib.td_s = 0.0123;
  const CameraModel camera(K);
  Landmark lm;
  lm.id = 3;
  lm.p_m = Eigen::Vector3d(0.4, 4.0, 0.8);
  ds.landmarks.push_back(lm);
  for (int k = 1; k < 18; ++k) {  // frames between samples, not near the ends
    CameraFrame f;
    f.t_ns = t0_ns + 50000000LL * k + 3300000LL;
    const double t_s = 1e-9 * static_cast<double>(f.t_ns + 12300000LL - t0_ns);
    const Eigen::Vector3d p_C = calib.T_C_I() * pose_at(t_s).inverse() * lm.p_m;
    FeatureObservation o;
    o.feature_id = lm.id;
    ASSERT_TRUE(camera.Project(p_C, &o.uv_px));
    f.features.push_back(o);
    ds.frames.push_back(f);
  }
  const FeatureModelCheck cubic = CheckFeatureModel(ds, calib, K);
  EXPECT_EQ(cubic.count, 17);
  EXPECT_LT(cubic.max_px, 1e-6) << cubic.Summary();
  FeatureTruthOptions o;
  o.interpolation = GroundTruthInterpolation::kLinear;
  const FeatureModelCheck linear = CheckFeatureModel(ds, calib, K, o);
  EXPECT_GT(linear.max_px, 1e-3) << linear.Summary();
}

TEST(RenoiseFeatures, SigmaZeroReproducesNoiseFreeSimulatedPixels) {
  const sim::SimulatedRun run = sim::Simulate(ShortQsVio(0.0), 3);
  RenoiseCounts counts;
  const Dataset out = RenoiseFeatures(run.dataset, run.truth.calib, run.truth.calib.intrinsics,
                                      0.0, 11, {}, &counts);
  EXPECT_EQ(counts.renoised, CountObservations(run.dataset));
  EXPECT_EQ(counts.kept(), 0);
  ASSERT_EQ(out.frames.size(), run.dataset.frames.size());
  double max_diff = 0;
  for (size_t i = 0; i < out.frames.size(); ++i) {
    ASSERT_EQ(out.frames[i].t_ns, run.dataset.frames[i].t_ns);
    ASSERT_EQ(out.frames[i].features.size(), run.dataset.frames[i].features.size());
    for (size_t j = 0; j < out.frames[i].features.size(); ++j) {
      ASSERT_EQ(out.frames[i].features[j].feature_id, run.dataset.frames[i].features[j].feature_id);
      max_diff = std::max(max_diff, (out.frames[i].features[j].uv_px -
                                     run.dataset.frames[i].features[j].uv_px).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(max_diff, 1e-9);
  EXPECT_EQ(out.imu.size(), run.dataset.imu.size());
  EXPECT_EQ(out.landmarks.size(), run.dataset.landmarks.size());
  EXPECT_EQ(out.groundtruth.size(), run.dataset.groundtruth.size());
}

TEST(RenoiseFeatures, SeedIsDeterministicAndSigmaIsTheNewNoise) {
  const sim::SimulatedRun run = sim::Simulate(ShortQsVio(0.5), 3);
  const TruePixels truth = ComputeTruePixels(run.dataset, run.truth.calib,
                                             run.truth.calib.intrinsics);
  const double sigma = 2.0;
  const Dataset a = RenoiseFeatures(run.dataset, truth, sigma, 7);
  const Dataset b = RenoiseFeatures(run.dataset, truth, sigma, 7);
  const Dataset c = RenoiseFeatures(run.dataset, truth, sigma, 8);
  int64_t same_ab = 0, same_ac = 0, n = 0;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    for (size_t j = 0; j < a.frames[i].features.size(); ++j) {
      ++n;
      same_ab += a.frames[i].features[j].uv_px == b.frames[i].features[j].uv_px;
      same_ac += a.frames[i].features[j].uv_px == c.frames[i].features[j].uv_px;
    }
  }
  EXPECT_EQ(same_ab, n);
  EXPECT_EQ(same_ac, 0);
  // The re-noised data carry the new noise, not the recorded 0.5 px.
  const FeatureModelCheck ca = CheckFeatureModel(a, truth);
  const FeatureModelCheck cc = CheckFeatureModel(c, truth);
  for (const FeatureModelCheck& k : {ca, cc}) {
    EXPECT_EQ(k.count, n);
    EXPECT_NEAR(k.std_px.x(), sigma, 0.04 * sigma) << k.Summary();
    EXPECT_NEAR(k.std_px.y(), sigma, 0.04 * sigma) << k.Summary();
  }
  // Different seeds draw independent noise: their difference has std sigma * sqrt(2).
  double sq = 0;
  for (size_t i = 0; i < a.frames.size(); ++i) {
    for (size_t j = 0; j < a.frames[i].features.size(); ++j) {
      sq += (a.frames[i].features[j].uv_px - c.frames[i].features[j].uv_px).squaredNorm();
    }
  }
  EXPECT_NEAR(std::sqrt(sq / (2.0 * n)), sigma * std::sqrt(2.0), 0.05 * sigma);
}

TEST(RenoiseFeatures, ObservationsWithoutTruthAreKeptAndCounted) {
  const sim::SimulatedRun run = sim::Simulate(ShortQsVio(0.5), 3);
  Dataset ds = run.dataset;
  // An unknown landmark: drop the landmark of the first frame's first observation.
  const int64_t lost_id = ds.frames.front().features.front().feature_id;
  int64_t lost_obs = 0;
  for (const CameraFrame& f : ds.frames) {
    for (const FeatureObservation& o : f.features) lost_obs += o.feature_id == lost_id;
  }
  ds.landmarks.erase(std::remove_if(ds.landmarks.begin(), ds.landmarks.end(),
                                    [&](const Landmark& l) { return l.id == lost_id; }),
                     ds.landmarks.end());
  // No ground truth for the last second.
  const int64_t gt_end_ns = ds.groundtruth.back().t_ns - 1000000000LL;
  while (ds.groundtruth.back().t_ns > gt_end_ns) ds.groundtruth.pop_back();
  const int64_t td_ns = static_cast<int64_t>(std::llround(run.truth.calib.td_s * 1e9));
  int64_t late_obs = 0;
  for (const CameraFrame& f : ds.frames) {
    if (f.t_ns + td_ns <= gt_end_ns) continue;
    for (const FeatureObservation& o : f.features) late_obs += o.feature_id != lost_id;
  }
  ASSERT_GT(lost_obs, 0);
  ASSERT_GT(late_obs, 0);

  const FeatureModelCheck check =
      CheckFeatureModel(ds, run.truth.calib, run.truth.calib.intrinsics);
  EXPECT_EQ(check.no_landmark, lost_obs);
  EXPECT_EQ(check.no_groundtruth, late_obs);
  EXPECT_EQ(check.projection_failed, 0);
  EXPECT_EQ(check.count, CountObservations(ds) - lost_obs - late_obs);

  RenoiseCounts counts;
  const Dataset out =
      RenoiseFeatures(ds, run.truth.calib, run.truth.calib.intrinsics, 1.0, 2, {}, &counts);
  EXPECT_EQ(counts.no_landmark, lost_obs);
  EXPECT_EQ(counts.no_groundtruth, late_obs);
  EXPECT_EQ(counts.renoised, check.count);
  int64_t kept_as_recorded = 0, changed = 0;
  for (size_t i = 0; i < out.frames.size(); ++i) {
    const bool late = ds.frames[i].t_ns + td_ns > gt_end_ns;
    for (size_t j = 0; j < out.frames[i].features.size(); ++j) {
      const bool unchanged = out.frames[i].features[j].uv_px == ds.frames[i].features[j].uv_px;
      if (late || ds.frames[i].features[j].feature_id == lost_id) {
        kept_as_recorded += unchanged;
      } else {
        changed += !unchanged;
      }
    }
  }
  EXPECT_EQ(kept_as_recorded, lost_obs + late_obs);
  EXPECT_EQ(changed, counts.renoised);
}

bool ThrowsNaming(const std::function<void()>& f, const std::string& needle) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    return what.find(needle) != std::string::npos;
  }
  ADD_FAILURE() << "no InputError (expected one naming '" << needle << "')";
  return false;
}

TEST(RenoiseFeatures, MissingInputsThrowNamingWhatIsMissing) {
  const sim::SimulatedRun run = sim::Simulate(ShortQsVio(0.5), 3);
  const CameraImuCalibration& calib = run.truth.calib;
  Dataset no_lm = run.dataset;
  no_lm.landmarks.clear();
  EXPECT_TRUE(ThrowsNaming([&] { ComputeTruePixels(no_lm, calib, calib.intrinsics); },
                           "landmarks.csv"));
  Dataset no_gt = run.dataset;
  no_gt.groundtruth.clear();
  EXPECT_TRUE(ThrowsNaming([&] { RenoiseFeatures(no_gt, calib, calib.intrinsics, 1.0, 1); },
                           "ground truth"));
  Dataset no_features = run.dataset;
  for (CameraFrame& f : no_features.frames) f.features.clear();
  EXPECT_TRUE(ThrowsNaming([&] { CheckFeatureModel(no_features, calib, calib.intrinsics); },
                           "features.csv"));
  EXPECT_TRUE(ThrowsNaming([&] { RenoiseFeatures(run.dataset, calib, calib.intrinsics, -1.0, 1); },
                           "pixel sigma"));
  EXPECT_TRUE(ThrowsNaming(
      [&] { ComputeTruePixels(run.dataset, calib, CameraIntrinsics{}); }, ""));
  // True pixels of another dataset.
  const TruePixels truth = ComputeTruePixels(run.dataset, calib, calib.intrinsics);
  Dataset shorter = run.dataset;
  shorter.frames.pop_back();
  EXPECT_TRUE(ThrowsNaming([&] { RenoiseFeatures(shorter, truth, 1.0, 1); }, "another dataset"));
  FeatureTruthOptions bad;
  bad.min_depth_m = 0;
  EXPECT_EQ(FeatureTruthOptions{}.validate(), "");
  EXPECT_NE(bad.validate(), "");
  EXPECT_TRUE(ThrowsNaming([&] { ComputeTruePixels(run.dataset, calib, calib.intrinsics, bad); },
                           "min_depth_m"));
}

}  // namespace
}  // namespace eval
}  // namespace tdvio

// MSCKF mode through the Estimator (not the raw updater): the clone window, tracks and
// marginalisation of filter/msckf_mode.h driven by Estimator::AddImu/AddFrame via RunReplay.
// Oracle: the seeded simulator (qs-vio: true td 15 ms, estimate started at 0).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/filter/estimator.h"
#include "eval/monte_carlo.h"
#include "filter/static_init.h"
#include "math/so3.h"
#include "pipeline/replay.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"
#include "update/msckf_tracks.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

struct RunOutcome {
  double final_td_s = 0, final_sigma_td_s = 0, max_position_error_m = 0;
  ReplayResult replay;
};

RunOutcome RunQsVio(const sim::SimulatedRun& run, const Dataset& ds) {
  const sim::SimTruth& truth = run.truth;
  CameraImuCalibration guess = truth.calib;
  guess.td_s = 0.0;  // true 15 ms
  guess.q_C_I = Eigen::Quaterniond(so3::Exp(Eigen::Vector3d(0.005, -0.006, 0.004)) *
                                   truth.calib.q_C_I.toRotationMatrix());
  guess.p_C_I = truth.calib.p_C_I + Eigen::Vector3d(0.01, -0.01, 0.005);
  EstimatorOptions o;
  o.mode = FilterMode::kMsckf;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = truth.pixel_noise_px;
  o.prior.td_sigma_s = 0.03;
  o.prior.extrinsic_rotation_sigma_rad = 0.01;
  o.prior.extrinsic_translation_sigma_m = 0.02;
  Estimator est(o, guess, truth.noise);
  GroundTruthSample g0;
  EXPECT_TRUE(InterpolateGroundTruth(ds.groundtruth, ds.frames.front().t_ns, &g0));
  est.SetGroundTruthInit(g0);
  RunOutcome out;
  ReplayOptions ro;
  ro.on_processed = [&](const FrameResult&, const Estimator& e) {
    GroundTruthSample g;
    if (!InterpolateGroundTruth(ds.groundtruth, e.estimate().t_ns, &g)) return;
    out.max_position_error_m =
        std::max(out.max_position_error_m, (g.p_G_I - e.estimate().p_G_I).norm());
  };
  out.replay = RunReplay(ds, &est, ro);
  out.final_td_s = est.estimate().td_s;
  out.final_sigma_td_s = est.estimate().sigma_td_s();
  EXPECT_LE(est.estimate().clones, o.msckf.max_clones);
  return out;
}

sim::SimulatedRun ShortQsVio() {
  sim::SimulationConfig sc = sim::ScenarioConfig("qs-vio");
  sc.duration_s = 20.0;
  return sim::Simulate(sc, 11);
}

TEST(MsckfMode, QsVioTdConvergesThroughTheEstimator) {
  const sim::SimulatedRun run = ShortQsVio();
  const RunOutcome r = RunQsVio(run, run.dataset);
  const EstimatorCounters& c = r.replay.counters;
  std::printf("qs-vio 20 s: td %.3f ms (true %.3f, sigma %.3f), max position error %.3f m, "
              "frames used %lld of %zu\n  %s\n",
              r.final_td_s * 1e3, run.truth.calib.td_s * 1e3, r.final_sigma_td_s * 1e3,
              r.max_position_error_m, static_cast<long long>(c.frames_used),
              run.dataset.frames.size(), c.msckf.Summary().c_str());
  ASSERT_FALSE(r.replay.stopped) << r.replay.stop_reason;
  EXPECT_NEAR(r.final_td_s, run.truth.calib.td_s, 0.5e-3);
  EXPECT_LT(r.max_position_error_m, 0.3);
  EXPECT_GT(c.frames_used, static_cast<int64_t>(run.dataset.frames.size()) / 2);
  EXPECT_GT(c.msckf.tracks_used, 0);
  EXPECT_EQ(c.observations.used, c.msckf.observations_used);
  // Timing is filled for processed frames.
  double ms = 0;
  for (const FrameResult& f : r.replay.frames) ms += f.update_wall_ms;
  EXPECT_GT(ms, 0.0);
}

TEST(MsckfMode, GrossOutliersAreRejectedAndCounted) {
  const sim::SimulatedRun run = ShortQsVio();
  const RunOutcome clean = RunQsVio(run, run.dataset);
  // 5% of the observations moved by 30-60 px in a random direction (fixed seed).
  Dataset bad = run.dataset;
  sim::SimRng rng = testing::TestRng(5);
  int64_t outliers = 0;
  for (CameraFrame& f : bad.frames) {
    for (FeatureObservation& ob : f.features) {
      if (rng.Uniform() >= 0.05) continue;
      const double a = 2 * kPi * rng.Uniform(), m = 30 + 30 * rng.Uniform();
      ob.uv_px += m * Eigen::Vector2d(std::cos(a), std::sin(a));
      ++outliers;
    }
  }
  const RunOutcome r = RunQsVio(run, bad);
  auto rejected = [](const MsckfCounters& c) {
    return c.gated +
           c.triangulation[static_cast<int>(TriangulationStatus::kLargeReprojectionError)];
  };
  const int64_t extra = rejected(r.replay.counters.msckf) - rejected(clean.replay.counters.msckf);
  std::printf("outliers %lld: tracks gated/large-reprojection %lld (clean run %lld), td %.3f ms, "
              "max position error %.3f m\n  %s\n",
              static_cast<long long>(outliers), static_cast<long long>(rejected(r.replay.counters.msckf)),
              static_cast<long long>(rejected(clean.replay.counters.msckf)), r.final_td_s * 1e3,
              r.max_position_error_m, r.replay.counters.msckf.Summary().c_str());
  ASSERT_FALSE(r.replay.stopped) << r.replay.stop_reason;
  ASSERT_GT(outliers, 100);
  // Most outliers end their track in a rejection (some fall in tracks too short to use).
  EXPECT_GT(extra, outliers / 2);
  EXPECT_GT(r.replay.counters.observations.unused_track,
            clean.replay.counters.observations.unused_track);
  EXPECT_NEAR(r.final_td_s, run.truth.calib.td_s, 0.5e-3);
  EXPECT_LT(r.max_position_error_m, 0.3);
}

TEST(MsckfMode, FirstUpdateWaitsForAFullWindow) {
  // qs-vio from ground truth: no update before the window holds min(first_update_clones,
  // max_clones) clones, then one update with every track that ended so far and every track
  // over the whole first window (without the deferral: updates from frame 4).
  const sim::SimulatedRun run = ShortQsVio();
  const Dataset& ds = run.dataset;
  EstimatorOptions o;
  o.mode = FilterMode::kMsckf;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = run.truth.pixel_noise_px;
  for (const bool defer : {true, false}) {
    o.msckf.defer_first_update = defer;
    Estimator est(o, run.truth.calib, run.truth.noise);
    GroundTruthSample g0;
    ASSERT_TRUE(InterpolateGroundTruth(ds.groundtruth, ds.frames.front().t_ns, &g0));
    est.SetGroundTruthInit(g0);
    int processed = 0, first_update = -1;
    int64_t first_tracks = 0, tracks_before = 0;
    ReplayOptions ro;
    ro.on_processed = [&](const FrameResult& f, const Estimator&) {
      ++processed;
      if (f.msckf.updates > 0 && first_update < 0) {
        first_update = processed;
        first_tracks = f.msckf.tracks;
      }
      if (first_update < 0) tracks_before += f.msckf.tracks;
    };
    const ReplayResult rr = RunReplay(ds, &est, ro);
    ASSERT_FALSE(rr.stopped) << rr.stop_reason;
    std::printf("defer %d: first update at processed frame %d with %lld tracks (%lld given "
                "before)\n", defer, first_update, static_cast<long long>(first_tracks),
                static_cast<long long>(tracks_before));
    if (defer) {
      // The initialisation frame is processed first and gets the first clone.
      EXPECT_EQ(first_update, std::min(o.msckf.first_update_clones, o.msckf.max_clones));
      EXPECT_EQ(tracks_before, 0);
      EXPECT_GT(first_tracks, 20);
    } else {
      EXPECT_LT(first_update, std::min(o.msckf.first_update_clones, o.msckf.max_clones));
    }
  }
  // msckf.max_track_length = max_clones + 1: a track as long as all the clones the update
  // sees ends then (not one earlier).
  MsckfTrackCollector tracks(o.msckf.max_clones + 1);
  std::vector<MsckfTrack> ended;
  for (int k = 0; k <= o.msckf.max_clones; ++k) {
    FeatureObservation f;
    f.feature_id = 7;
    ended = tracks.AddFrame(k, {f});
    if (k < o.msckf.max_clones) EXPECT_TRUE(ended.empty()) << k;
  }
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0].observations.size(), static_cast<size_t>(o.msckf.max_clones + 1));
}

TEST(MsckfMode, QsVioMonteCarloTrialThatDivergedWithEarlyUpdates) {
  // Seed 2, trial 8 (td 5 ms): the first updates on 2-3 short tracks with the covariance
  // at its priors moved td by 15 ms, velocity by 0.7 m/s and the attitude by 0.5 deg, after
  // which every track was gated and the filter dead-reckoned (~200 m off at 30 s).
  MonteCarloOptions mc = MonteCarloDefaults("qs-vio");
  mc.seed = 2;
  mc.fixed_td_s = 0.005;
  const TrialResult t = RunMonteCarloTrial(mc, 8);
  ASSERT_TRUE(t.ok) << t.failure;
  ASSERT_GT(t.samples, 0);
  const double p_rmse = std::sqrt(t.sq_p_m2 / t.samples);
  const double nees_imu = t.nees_imu / t.samples;
  std::printf("seed 2 trial 8: final td error %.4f ms (sigma %.4f), p RMSE %.3f m, IMU NEES "
              "%.1f\n", 1e3 * t.final_td_error_s, 1e3 * t.final_td_sigma_s, p_rmse, nees_imu);
  EXPECT_LT(std::abs(t.final_td_error_s), 4 * t.final_td_sigma_s);
  EXPECT_LT(std::abs(t.final_td_error_s), 0.2e-3);
  EXPECT_LT(p_rmse, 0.2);
  EXPECT_LT(nees_imu, 45.0);  // 3x its dimension
}

TEST(MsckfMode, ImuStaticInitAtRest) {
  // At rest, tilted: f_I = R_G_I^T (0, 0, g) + ba, rate = bg, plus noise.
  const Eigen::Quaterniond q_true(so3::Exp(Eigen::Vector3d(0.1, -0.2, 0.7)));
  const Eigen::Vector3d bg(0.01, -0.02, 0.005);
  ImuBuffer imu;
  sim::SimRng rng = testing::TestRng(3);
  for (int i = 0; i <= 400; ++i) {
    ImuSample s;
    s.t_ns = SecondsToNs(0.005 * i);
    s.w_I_rad_s = bg + 1e-3 * rng.Normal3();
    s.a_I_mps2 = q_true.conjugate() * Eigen::Vector3d(0, 0, 9.81) + 0.02 * rng.Normal3();
    imu.Add(s);
  }
  InitOptions io;
  io.wait_for_motion = false;  // the guess at the frame (the default waits for motion)
  InitGuess g;
  std::string why;
  ASSERT_TRUE(ImuStaticInit(imu, SecondsToNs(2.0), io, 9.81, &g, &why)) << why;
  // Gravity direction in I matches (roll/pitch); yaw is the gauge.
  const Eigen::Vector3d up_true = q_true.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_est = g.x.q_G_I.conjugate() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, up_true.dot(up_est))), 2e-3);
  EXPECT_LT((g.x.bg_rad_s - bg).norm(), 5e-4);
  EXPECT_LT(g.x.ba_mps2.norm(), 0.01);
  EXPECT_EQ(g.x.v_G_I.norm(), 0.0);
  EXPECT_EQ(g.t_ns, SecondsToNs(2.0));
  const Eigen::Vector3d x_G = g.x.q_G_I * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(x_G.y(), x_G.x()), 0.0, 1e-9);  // yaw 0
  // Moving (specific force varying) -> refused with the reason; uncovered window too.
  ImuBuffer moving;
  for (int i = 0; i <= 400; ++i) {
    ImuSample s;
    s.t_ns = SecondsToNs(0.005 * i);
    s.a_I_mps2 = Eigen::Vector3d(0, 0, 9.81 + 4.0 * std::sin(0.03 * i));  // norm std 2.8
    moving.Add(s);
  }
  EXPECT_FALSE(ImuStaticInit(moving, SecondsToNs(2.0), io, 9.81, &g, &why));
  EXPECT_NE(why.find("not at rest"), std::string::npos) << why;
  EXPECT_FALSE(ImuStaticInit(imu, SecondsToNs(0.5), io, 9.81, &g, &why));
}

TEST(MsckfMode, OptionsSectionParsesValidatesAndPrints) {
  EstimatorOptions o = ParseEstimatorOptions(
      "mode: msckf\nmsckf:\n  max_clones: 8\n  gating_probability: 0.9\n"
      "  triangulation:\n    max_reprojection_error: 0.02\n  pixel_sigma_px: 0.5\n"
      "  defer_first_update: false\n  max_track_length: 6\n",
      "t");
  EXPECT_EQ(o.mode, FilterMode::kMsckf);
  EXPECT_EQ(o.msckf.max_clones, 8);
  EXPECT_NEAR(o.msckf.updater.gating_probability, 0.9, 1e-15);
  std::ostringstream os;
  o.Print(os);
  const EstimatorOptions p = ParseEstimatorOptions(os.str(), "printed");
  EXPECT_EQ(p.msckf.max_clones, 8);
  EXPECT_NEAR(p.msckf.updater.triangulation.max_reprojection_error, 0.02, 1e-15);
  EXPECT_NEAR(p.msckf.pixel_sigma_px, 0.5, 1e-15);
  EXPECT_FALSE(o.msckf.defer_first_update);
  EXPECT_FALSE(p.msckf.defer_first_update);
  EXPECT_EQ(p.msckf.max_track_length, 6);
  EXPECT_TRUE(EstimatorOptions().msckf.defer_first_update);
  EstimatorOptions len;
  len.msckf.max_track_length = len.msckf.max_clones + 2;
  EXPECT_NE(len.validate().find("msckf.max_track_length"), std::string::npos);
  len.msckf.max_track_length = len.msckf.max_clones + 1;
  EXPECT_EQ(len.validate(), "");
  EstimatorOptions bad;
  bad.msckf.max_clones = 1;
  EXPECT_NE(bad.validate().find("msckf.max_clones"), std::string::npos);
  try {
    ParseEstimatorOptions("msckf:\n  window: 3\n", "y");
    ADD_FAILURE() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("msckf.window"), std::string::npos) << e.what();
  }
  // A key of an earlier layout says where it went.
  try {
    ParseEstimatorOptions("msckf:\n  max_reprojection_error: 0.02\n", "z");
    ADD_FAILURE() << "moved key accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("msckf.triangulation.max_reprojection_error"),
              std::string::npos)
        << e.what();
  }
  // SetMapLandmarks is a map-mode call.
  CameraImuCalibration c;
  c.intrinsics.fu_px = c.intrinsics.fv_px = 400;
  c.intrinsics.cu_px = 320;
  c.intrinsics.cv_px = 240;
  c.intrinsics.width_px = 640;
  c.intrinsics.height_px = 480;
  ImuNoise noise;
  noise.gyro_noise_density = 1e-4;
  noise.gyro_random_walk = 1e-5;
  noise.accel_noise_density = 1e-3;
  noise.accel_random_walk = 1e-4;
  noise.rate_hz = 200;
  Estimator est(o, c, noise);
  EXPECT_THROW(est.SetMapLandmarks({Landmark{}}, LandmarkFrame::kWorld), InputError);
}

TEST(MsckfMode, QsVioSurvivesInitialStateDrawnFromTheDefaultPrior) {
  // The Monte Carlo draws the initial IMU state from the estimator's default init prior
  // (velocity 0.5 m/s, attitude 1.15 deg, position 5 cm). Seed 2, td 5 ms: with plain EKF
  // updates every such trial diverged (hundreds of metres); with only the first update
  // iterated, trials 10 and 18 still did. The iterated updates (first one, then any with a
  // correction above 0.5 prior sigmas) keep both (docs/math/msckf.md, "Iterated update").
  MonteCarloOptions mc = MonteCarloDefaults("qs-vio");
  ASSERT_TRUE(mc.perturb_initial_state);
  mc.estimator.mode = FilterMode::kMsckf;
  mc.seed = 2;
  mc.fixed_td = true;
  mc.fixed_td_s = 0.005;
  for (int index : {0, 10, 18}) {
    const TrialResult t = RunMonteCarloTrial(mc, index);
    ASSERT_TRUE(t.ok) << t.failure;
    ASSERT_GT(t.samples, 0);
    const double p_rmse = std::sqrt(t.sq_p_m2 / t.samples);
    const double nees_imu = t.nees_imu / t.samples;
    std::printf("seed 2 trial %d: final td error %.4f ms (sigma %.4f), p RMSE %.3f m, IMU NEES "
                "%.1f\n", index, 1e3 * t.final_td_error_s, 1e3 * t.final_td_sigma_s, p_rmse,
                nees_imu);
    EXPECT_LT(std::abs(t.final_td_error_s), 0.2e-3) << "trial " << index;
    EXPECT_LT(p_rmse, 0.3) << "trial " << index;  // the position prior (5 cm/axis) is unobservable
  }
  // Plain EKF updates (the old behaviour) on trial 10: diverged.
  mc.estimator.msckf.update_iterations = 1;
  const TrialResult plain = RunMonteCarloTrial(mc, 10);
  const double plain_p_rmse =
      plain.ok && plain.samples > 0 ? std::sqrt(plain.sq_p_m2 / plain.samples) : 1e9;
  std::printf("plain EKF updates, trial 10: p RMSE %.1f m\n", plain_p_rmse);
  EXPECT_GT(plain_p_rmse, 1.0);
}

TEST(MsckfMode, IteratedUpdateOptionsParseValidateAndPrint) {
  EstimatorOptions o = ParseEstimatorOptions(
      "msckf:\n  iterated_updates: 3\n  update_iterations: 5\n"
      "  iterate_min_correction_sigma: 0.25\n",
      "t");
  EXPECT_EQ(o.msckf.iterated_updates, 3);
  EXPECT_EQ(o.msckf.update_iterations, 5);
  EXPECT_NEAR(o.msckf.iterate_min_correction_sigma, 0.25, 1e-15);
  std::ostringstream os;
  o.Print(os);
  const EstimatorOptions p = ParseEstimatorOptions(os.str(), "printed");
  EXPECT_EQ(p.msckf.iterated_updates, 3);
  EXPECT_EQ(p.msckf.update_iterations, 5);
  EXPECT_NEAR(p.msckf.iterate_min_correction_sigma, 0.25, 1e-15);
  EstimatorOptions bad;
  bad.msckf.update_iterations = 0;
  EXPECT_NE(bad.validate().find("msckf.update_iterations"), std::string::npos);
  bad = EstimatorOptions();
  bad.msckf.iterated_updates = -1;
  EXPECT_NE(bad.validate().find("msckf.iterated_updates"), std::string::npos);
  bad = EstimatorOptions();
  bad.msckf.iterate_min_correction_sigma = -1;
  EXPECT_NE(bad.validate().find("msckf.iterate_min_correction_sigma"), std::string::npos);
}

}  // namespace
}  // namespace tdvio

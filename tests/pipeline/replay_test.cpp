#include "pipeline/replay.h"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/filter/estimator.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

TEST(InterpolateGroundTruth, LinearInPositionSlerpInRotation) {
  std::vector<GroundTruthSample> gt(2);
  gt[0].t_ns = 1000;
  gt[1].t_ns = 3000;
  gt[1].p_G_I = Eigen::Vector3d(2, -4, 6);
  gt[1].q_G_I = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
  gt[0].has_velocity = gt[1].has_velocity = true;
  gt[1].v_G_I = Eigen::Vector3d(1, 1, 1);
  GroundTruthSample s;
  ASSERT_TRUE(InterpolateGroundTruth(gt, 1500, &s));
  EXPECT_EQ(s.t_ns, 1500);
  EXPECT_TRUE(s.p_G_I.isApprox(Eigen::Vector3d(0.5, -1, 1.5), 1e-12));
  EXPECT_TRUE(s.v_G_I.isApprox(Eigen::Vector3d(0.25, 0.25, 0.25), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(s.q_G_I).angle(), 0.1, 1e-12);
  ASSERT_TRUE(InterpolateGroundTruth(gt, 3000, &s));
  EXPECT_TRUE(s.p_G_I.isApprox(gt[1].p_G_I));
  EXPECT_FALSE(InterpolateGroundTruth(gt, 999, &s));
  EXPECT_FALSE(InterpolateGroundTruth(gt, 3001, &s));
  EXPECT_FALSE(InterpolateGroundTruth({}, 0, &s));
}

// With td < 0 the first frames' IMU times precede the ground truth: the init starts at the
// first covered frame; none covered is an input error naming the dataset.
TEST(GroundTruthInitSample, StartsAtTheFirstFrameTheGroundTruthCovers) {
  Dataset ds;
  for (int k = 0; k < 5; ++k) ds.frames.push_back(CameraFrame{SecondsToNs(1.0 + 0.1 * k), "", {}});
  for (int k = 0; k <= 40; ++k) {
    GroundTruthSample g;
    g.t_ns = SecondsToNs(1.0 + 0.01 * k);
    g.p_G_I = Eigen::Vector3d(0.01 * k, 0, 0);
    ds.groundtruth.push_back(g);
  }
  EXPECT_EQ(GroundTruthInitSample(ds, 0.0, "ds").t_ns, SecondsToNs(1.0));
  const GroundTruthSample late = GroundTruthInitSample(ds, -0.075, "ds");
  EXPECT_EQ(late.t_ns, SecondsToNs(1.1 - 0.075));
  EXPECT_NEAR(late.p_G_I.x(), 0.025, 1e-9);
  try {
    GroundTruthInitSample(ds, 1.0, "my_dataset");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("my_dataset"), std::string::npos) << e.what();
  }
}

TEST(ShiftCameraStamps, MovesEveryFrameByTheShift) {
  Dataset ds;
  ds.frames.resize(3);
  for (int i = 0; i < 3; ++i) ds.frames[i].t_ns = 1000000000LL * (i + 1);
  ShiftCameraStamps(&ds, -0.035);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(ds.frames[i].t_ns, 1000000000LL * (i + 1) - 35000000);
}

}  // namespace
}  // namespace tdvio

namespace tdvio {
namespace {

TEST(DiagnoseRun, NamesStoppedAndLostTrackRuns) {
  ReplayResult healthy;
  healthy.counters.frames_used = 95;
  healthy.counters.frames_no_update = 5;
  EXPECT_EQ(DiagnoseRun(healthy), "");

  ReplayResult lost = healthy;
  lost.counters.frames_used = 10;
  lost.counters.frames_no_update = 90;
  const std::string why = DiagnoseRun(lost);
  EXPECT_NE(why.find("lost track"), std::string::npos) << why;
  EXPECT_NE(why.find("90%"), std::string::npos) << why;
  EXPECT_NE(why.find("TD-ICP"), std::string::npos) << why;

  ReplayResult stopped = healthy;
  stopped.stopped = true;
  stopped.stop_reason = "covariance not positive semi-definite";
  EXPECT_NE(DiagnoseRun(stopped).find("covariance"), std::string::npos);

  ReplayResult never;
  EXPECT_NE(DiagnoseRun(never).find("never initialised"), std::string::npos);

  // The health monitor's verdict: lost at the end is a diagnosis (exit 3); a loss the filter
  // recovered from is a warning, not a diagnosis.
  ReplayResult monitor_lost = healthy;
  monitor_lost.t0_ns = 1'000'000'000;
  monitor_lost.health.lost = true;
  monitor_lost.health.losses = 1;
  monitor_lost.health.lost_t_ns = 13'500'000'000;
  monitor_lost.health.first_lost_t_ns = 13'500'000'000;
  monitor_lost.health.reason = "locked out: no update for 2.1 s";
  const std::string lost_why = DiagnoseRun(monitor_lost);
  EXPECT_NE(lost_why.find("12.5"), std::string::npos) << lost_why;
  EXPECT_NE(lost_why.find("locked out"), std::string::npos) << lost_why;
  ReplayResult recovered = monitor_lost;
  recovered.health.lost = false;
  recovered.health.recoveries = 1;
  EXPECT_EQ(DiagnoseRun(recovered), "");
  const std::vector<std::string> warnings = RunWarnings(recovered);
  EXPECT_TRUE(std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
    return w.find("recovered 1 time") != std::string::npos;
  }));
}

}  // namespace
}  // namespace tdvio

namespace tdvio {
namespace {

// The real-time factor's data span is what was replayed: --end-s cuts it.
// A front end run ahead on a worker thread (ReplayOptions::prepare_ahead) changes nothing:
// the same frames dropped, the same estimate after every frame, to the last bit.
TEST(RunReplay, PreparingFramesAheadGivesTheSequentialResults) {
  sim::SimulationConfig sc = sim::ScenarioConfig("qs-vio");
  sc.duration_s = 8.0;
  const sim::SimulatedRun run = sim::Simulate(sc, 5);
  const Dataset& ds = run.dataset;
  auto replay = [&](int ahead) {
    EstimatorOptions o;
    o.mode = FilterMode::kMsckf;
    o.init.mode = InitMode::kGroundTruth;
    o.update.pixel_sigma_px = run.truth.pixel_noise_px;
    Estimator est(o, run.truth.calib, run.truth.noise);
    GroundTruthSample g0;
    EXPECT_TRUE(InterpolateGroundTruth(ds.groundtruth, ds.frames.front().t_ns, &g0));
    est.SetGroundTruthInit(g0);
    ReplayOptions ro;
    ro.prepare_ahead = ahead;
    ro.end_t_ns = ds.imu.front().t_ns + SecondsToNs(7.0);
    int64_t calls = 0;
    // A "front end" that drops every 9th frame and every feature with id % 4 == 1.
    ro.prepare_frame = [&calls](CameraFrame* f, std::string* why) {
      if (++calls % 9 == 0) {
        *why = "every 9th";
        return false;
      }
      std::vector<FeatureObservation> kept;
      for (const FeatureObservation& o : f->features) {
        if (o.feature_id % 4 != 1) kept.push_back(o);
      }
      f->features = kept;
      return true;
    };
    ReplayResult r = RunReplay(ds, &est, ro);
    EXPECT_GT(calls, 50);
    return r;
  };
  const ReplayResult seq = replay(0), par = replay(3);
  ASSERT_GT(seq.records.size(), 40u);
  EXPECT_GT(seq.frames_dropped_by_frontend, 5);
  EXPECT_EQ(par.frames_dropped_by_frontend, seq.frames_dropped_by_frontend);
  ASSERT_EQ(par.frames.size(), seq.frames.size());
  ASSERT_EQ(par.records.size(), seq.records.size());
  for (size_t i = 0; i < seq.records.size(); ++i) {
    const EstimateSnapshot &a = seq.records[i].estimate, &b = par.records[i].estimate;
    ASSERT_EQ(a.t_ns, b.t_ns) << i;
    EXPECT_EQ(a.td_s, b.td_s) << i;
    EXPECT_EQ(a.p_G_I, b.p_G_I) << i;
    EXPECT_EQ(a.sigma_td_s(), b.sigma_td_s()) << i;
  }
  EXPECT_EQ(par.counters.msckf.tracks_used, seq.counters.msckf.tracks_used);
  EXPECT_GT(seq.counters.msckf.tracks_used, 100);
}

TEST(RunReplay, DataSpanEndsWhereTheReplayEnded) {
  Dataset ds;
  for (int i = 0; i <= 1000; ++i) {  // 10 s at 100 Hz, at rest
    ImuSample s;
    s.t_ns = 1000000000LL + 10000000LL * i;
    s.a_I_mps2 = Eigen::Vector3d(0, 0, 9.81);
    ds.imu.push_back(s);
  }
  for (int i = 0; i <= 100; ++i) {  // 10 Hz frames without features
    CameraFrame f;
    f.t_ns = 1000000000LL + 100000000LL * i;
    ds.frames.push_back(f);
  }
  CameraImuCalibration calib;
  calib.intrinsics = {450, 450, 376, 240, DistortionModel::kNone, Eigen::Vector4d::Zero(), 752, 480};
  const ImuNoise noise{1.7e-4, 1.9e-5, 2.0e-3, 3.0e-3, 100.0};
  Estimator whole(EstimatorOptions{}, calib, noise);
  EXPECT_NEAR(RunReplay(ds, &whole).data_s, 10.0, 1e-9);
  Estimator part(EstimatorOptions{}, calib, noise);
  ReplayOptions ro;
  ro.end_t_ns = ds.imu.front().t_ns + SecondsToNs(4.0);
  EXPECT_NEAR(RunReplay(ds, &part, ro).data_s, 4.0, 1e-9);
}

}  // namespace
}  // namespace tdvio

namespace tdvio {
namespace {

TEST(RunWarnings, FlagsAGateRateFarAboveItsProbability) {
  ReplayResult r;
  r.gating_probability = 0.99;
  r.msckf_gating_probability = 0.95;
  r.counters.frames_used = 100;
  r.counters.observations.used = 9800;
  r.counters.observations.gated = 200;  // 2%: within 3x of the expected 1%
  EXPECT_TRUE(RunWarnings(r).empty());
  r.counters.observations.gated = 2500;  // 20%
  std::vector<std::string> w = RunWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("chi-square gate"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("noise"), std::string::npos) << w[0];
  // MSCKF: tracks, against the track gate's probability (5% expected at 0.95).
  ReplayResult m;
  m.gating_probability = 0.99;
  m.msckf_gating_probability = 0.95;
  m.counters.frames_used = 100;
  m.counters.msckf.tracks = 1000;
  m.counters.msckf.tracks_used = 900;
  m.counters.msckf.gated = 100;  // 10%
  EXPECT_TRUE(RunWarnings(m).empty());
  m.counters.msckf.gated = 300;  // 25%
  w = RunWarnings(m);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("feature tracks"), std::string::npos) << w[0];
  // Map mode: frames without an update (fewer than the lost-track diagnosis's half) were
  // fully gated; in MSCKF mode they are frames on which no track ended.
  m.counters.msckf.gated = 0;
  m.counters.frames_no_update = 20;
  EXPECT_TRUE(RunWarnings(m).empty());
  r.counters.observations.gated = 0;
  r.counters.frames_no_update = 20;
  w = RunWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("no usable update"), std::string::npos) << w[0];
}

TEST(DiagnoseRun, AStarvedFilterIsToldWhatToChangeNotToFixTd) {
  ReplayResult r;
  r.counters.frames_used = 100;
  r.health.lost = true;
  r.health.losses = 1;
  r.health.reason = "starved: no update for 5 s, 300 tracks lost before they spanned the frames "
                    "a landmark needs (slam.init_observations; ...)";
  const std::string d = DiagnoseRun(r);
  EXPECT_NE(d.find("slam.init_observations"), std::string::npos) << d;
  EXPECT_NE(d.find("dead-reckoned"), std::string::npos) << d;
  EXPECT_EQ(d.find("TD-ICP"), std::string::npos) << d;
  r.health.reason = "diverging: 30 of 40 tracks failed the chi-square gate";
  EXPECT_NE(DiagnoseRun(r).find("TD-ICP"), std::string::npos);
}

TEST(RunWarnings, FlagsPureSlamTracksLostBeforeTheInitialisation) {
  ReplayResult r;
  r.counters.frames_used = 100;
  r.counters.msckf.tracks = 400;
  r.counters.msckf.tracks_used = 400;
  r.counters.msckf.ended_before_init = 300;  // fewer than used: no warning
  EXPECT_TRUE(RunWarnings(r).empty());
  r.counters.msckf.ended_before_init = 500;
  const std::vector<std::string> w = RunWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("slam.init_observations"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("500 feature tracks"), std::string::npos) << w[0];
}

}  // namespace
}  // namespace tdvio

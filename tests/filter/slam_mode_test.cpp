// SLAM mode through the Estimator (filter/slam_mode.h): on 20 s (pure: 55 s) of lm-room (the seeded
// simulator: 50 wall landmarks re-observed around the room, 100 temporary points per frame,
// true td 20 ms, estimate started at 0), both variants keep the landmark cap, keep persistent
// landmarks out of view and update them again when they come back, marginalise temporary
// ones, and end with td and the landmarks consistent with the truth; pure EKF-SLAM's
// landmarks come from tracks of the length it is given.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "tdvio/filter/estimator.h"
#include "math/so3.h"
#include "pipeline/replay.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

struct SlamRun {
  int max_landmarks_seen = 0;
  int kept_out_of_view = 0;   ///< (frame, landmark) pairs: in the state, not in the frame
  int reobserved = 0;         ///< landmarks seen again after at least one frame out of view
  int temporary_removed = 0;  ///< landmarks gone from the state after one unseen frame
  double final_td_error_s = 0, final_td_sigma_s = 0;
  double landmark_nees = 0;
  int landmarks_at_end = 0;
  /// Fewest frames a feature had been seen in when it entered the state (its track's length
  /// at the initialisation, or more).
  int min_frames_seen_at_init = 1 << 30;
  bool stopped = false;
};

// init_observations < 0: the default.
SlamRun RunRoom(bool hybrid, int max_landmarks, double duration_s,
                double init_max_td_sigma_s = 0.0, int init_observations = -1) {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-room");
  cfg.duration_s = duration_s;
  cfg.time_offset.td0_s = 0.020;
  const sim::SimulatedRun run = sim::Simulate(cfg, 3);
  const Dataset& ds = run.dataset;
  CameraImuCalibration guess = run.truth.calib;
  guess.td_s = 0.0;
  guess.q_C_I = Eigen::Quaterniond(so3::Exp(Eigen::Vector3d(0.004, -0.005, 0.003)) *
                                   run.truth.calib.q_C_I.toRotationMatrix());
  guess.p_C_I = run.truth.calib.p_C_I + Eigen::Vector3d(0.01, -0.01, 0.005);
  EstimatorOptions o;
  o.mode = FilterMode::kSlam;
  o.slam.hybrid = hybrid;
  o.slam.max_landmarks = max_landmarks;
  o.slam.init_max_td_sigma_s = init_max_td_sigma_s;
  if (init_observations >= 0) o.slam.init_observations = init_observations;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = run.truth.pixel_noise_px;
  o.prior.td_sigma_s = 0.03;
  o.prior.extrinsic_rotation_sigma_rad = 0.01;
  o.prior.extrinsic_translation_sigma_m = 0.02;
  Estimator est(o, guess, run.truth.noise);
  GroundTruthSample g0;
  EXPECT_TRUE(InterpolateGroundTruth(ds.groundtruth, ds.frames.front().t_ns, &g0));
  est.SetGroundTruthInit(g0);
  std::map<int64_t, Eigen::Vector3d> truth;
  for (const Landmark& l : ds.landmarks) truth.emplace(l.id, l.p_m);
  std::map<int64_t, const CameraFrame*> frame_of;
  for (const CameraFrame& f : ds.frames) frame_of[f.t_ns] = &f;

  SlamRun out;
  std::set<int64_t> prev_ids, was_out_of_view;
  std::map<int64_t, int> frames_seen;
  ReplayOptions ro;
  ro.on_processed = [&](const FrameResult& fr, const Estimator& e) {
    const std::vector<LandmarkEstimate> lms = e.landmarks();
    out.max_landmarks_seen = std::max(out.max_landmarks_seen, static_cast<int>(lms.size()));
    std::set<int64_t> in_frame, ids;
    for (const FeatureObservation& f : frame_of.at(fr.t_cam_ns)->features) {
      in_frame.insert(f.feature_id);
      ++frames_seen[f.feature_id];
    }
    for (const LandmarkEstimate& l : lms) {
      if (prev_ids.count(l.feature_id) == 0) {
        out.min_frames_seen_at_init = std::min(out.min_frames_seen_at_init, frames_seen[l.feature_id]);
      }
      ids.insert(l.feature_id);
      if (in_frame.count(l.feature_id) == 0) {
        ++out.kept_out_of_view;
        was_out_of_view.insert(l.feature_id);
      } else if (was_out_of_view.erase(l.feature_id) > 0) {
        ++out.reobserved;
      }
    }
    for (int64_t id : prev_ids) {
      if (ids.count(id) == 0 && in_frame.count(id) == 0) ++out.temporary_removed;
    }
    prev_ids = ids;
  };
  const ReplayResult rr = RunReplay(ds, &est, ro);
  out.stopped = rr.stopped;
  out.final_td_error_s = est.estimate().td_s - cfg.time_offset.td0_s;
  out.final_td_sigma_s = est.estimate().sigma_td_s();
  const std::vector<LandmarkEstimate> lms = est.landmarks();
  out.landmarks_at_end = static_cast<int>(lms.size());
  for (const LandmarkEstimate& l : lms) {
    const Eigen::Vector3d d = truth.at(l.feature_id) - l.p_G_f;
    out.landmark_nees += d.dot(l.P.ldlt().solve(d));
  }
  if (!lms.empty()) out.landmark_nees /= static_cast<double>(lms.size());
  return out;
}

void ExpectSound(const SlamRun& r, int max_landmarks) {
  EXPECT_FALSE(r.stopped);
  EXPECT_LE(r.max_landmarks_seen, max_landmarks);
  EXPECT_GT(r.max_landmarks_seen, max_landmarks / 2);
  EXPECT_GT(r.kept_out_of_view, 0);    // persistent landmarks stay out of view
  EXPECT_GT(r.reobserved, 0);          // ... and are updated again when they come back
  EXPECT_GT(r.temporary_removed, 0);   // temporary ones are marginalised
  EXPECT_LT(std::abs(r.final_td_error_s), 4.0 * r.final_td_sigma_s)
      << r.final_td_error_s << " +- " << r.final_td_sigma_s;
  EXPECT_LT(std::abs(r.final_td_error_s), 0.5e-3);
  EXPECT_GT(r.landmarks_at_end, 0);
  EXPECT_LT(r.landmark_nees, 9.0);  // 3 expected; a consistent filter is far below 9
}

TEST(SlamMode, HybridKeepsTheCapAndPersistentLandmarksAndFindsTd) {
  const SlamRun r = RunRoom(true, 40, 20.0);
  ExpectSound(r, 40);
}

TEST(SlamMode, PureEkfSlamKeepsTheCapAndPersistentLandmarksAndFindsTd) {
  // Pure EKF-SLAM fills the cap with temporary points: the walls come back after a lap
  // (47.5 s).
  const SlamRun r = RunRoom(false, 60, 55.0);
  ExpectSound(r, 60);
}

// slam.init_observations: pure EKF-SLAM initialises a landmark from a track of that many
// frames (5 by default) or, with 0, only from a track of the MSCKF track length
// (msckf.max_clones = 15 observations; docs/math/slam.md, "How long a baseline").
TEST(SlamMode, PureEkfSlamInitialisesFromTracksOfTheGivenLength) {
  const SlamRun five = RunRoom(false, 60, 20.0);
  EXPECT_FALSE(five.stopped);
  EXPECT_GE(five.min_frames_seen_at_init, 5);
  EXPECT_LT(five.min_frames_seen_at_init, 15);
  const SlamRun whole = RunRoom(false, 60, 20.0, 0.0, 0);
  EXPECT_FALSE(whole.stopped);
  EXPECT_GT(whole.max_landmarks_seen, 0);
  EXPECT_GE(whole.min_frames_seen_at_init, 15);
}

// Pure EKF-SLAM on lm-loop (points tracked 15 frames), 20 clones, with
// slam.init_observations `init`; `short_from_s`..`short_to_s`: the feature ids change every
// 4 frames there, so no track lives longer.
ReplayResult RunLoopPure(int init_observations, double duration_s, double short_from_s = 0,
                         double short_to_s = 0) {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-loop");
  cfg.duration_s = duration_s;
  sim::SimulatedRun sr = sim::Simulate(cfg, 4);
  const int64_t t0 = sr.dataset.frames.front().t_ns;
  for (size_t k = 0; k < sr.dataset.frames.size(); ++k) {
    CameraFrame& f = sr.dataset.frames[k];
    const double t_s = 1e-9 * static_cast<double>(f.t_ns - t0);
    if (t_s < short_from_s || t_s >= short_to_s) continue;
    for (FeatureObservation& o : f.features) o.feature_id += 1'000'000 * static_cast<int64_t>(k / 4 + 1);
  }
  EstimatorOptions o;
  o.mode = FilterMode::kSlam;
  o.slam.hybrid = false;
  o.slam.init_observations = init_observations;
  o.msckf.max_clones = 20;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = sr.truth.pixel_noise_px;
  Estimator est(o, sr.truth.calib, sr.truth.noise);
  GroundTruthSample g0;
  EXPECT_TRUE(InterpolateGroundTruth(sr.dataset.groundtruth, t0, &g0));
  est.SetGroundTruthInit(g0);
  return RunReplay(sr.dataset, &est, ReplayOptions{});
}

// Pure EKF-SLAM whose features do not live the frames a landmark needs (lm-loop's 15-frame
// tracks, init_observations 0 = the 20-clone window) has no visual update after its first
// window: the health monitor says so ("starved", naming the option) instead of letting it
// dead-reckon in silence, and does not re-initialise it. At the track length (15) it is
// not starved.
TEST(SlamMode, PureEkfSlamWithTracksShorterThanItsInitialisationSaysItIsStarved) {
  const ReplayResult starved = RunLoopPure(0, 15.0);
  EXPECT_TRUE(starved.health.lost);
  EXPECT_NE(starved.health.reason.find("starved"), std::string::npos) << starved.health.reason;
  EXPECT_NE(starved.health.reason.find("slam.init_observations"), std::string::npos);
  EXPECT_EQ(starved.health.losses, 1);
  EXPECT_EQ(starved.health.recoveries, 0) << "no re-initialisation for a starved filter";
  EXPECT_GT(starved.counters.msckf.ended_before_init, 100);
  const ReplayResult fed = RunLoopPure(15, 15.0);
  EXPECT_FALSE(fed.health.lost) << fed.health.reason;
  EXPECT_EQ(fed.health.losses, 0);
  // Points that leave the view sooner (lm-loop moves at ~5 m/s) still end short.
  EXPECT_GT(fed.counters.msckf.tracks_used, 100) << fed.counters.msckf.Summary();
  EXPECT_LT(fed.counters.msckf.ended_before_init, starved.counters.msckf.ended_before_init);
}

// A starvation that ends (tracks of at most 4 frames from 8 to 16 s, then the scenario's
// own again): declared after 5 s without an update, over at the next update.
TEST(SlamMode, StarvationEndsWithTheNextUpdate) {
  const ReplayResult r = RunLoopPure(15, 25.0, 8.0, 16.0);
  EXPECT_EQ(r.health.losses, 1);
  EXPECT_NE(r.health.reason.find("starved"), std::string::npos) << r.health.reason;
  EXPECT_FALSE(r.health.lost);
  EXPECT_EQ(r.health.recoveries, 1);
  const double lost_s = 1e-9 * static_cast<double>(r.health.first_lost_t_ns - r.t0_ns);
  EXPECT_GT(lost_s, 13.0);
  EXPECT_LT(lost_s, 16.5);
}

// slam.init_max_td_sigma_s: no landmark while td's sigma is above it. A wait td never ends
// (1 us) leaves the hybrid an MSCKF that still finds td; a 1 ms wait ends, and the run is
// as sound as without it.
TEST(SlamMode, LandmarksWaitForTdToSettle) {
  const SlamRun never = RunRoom(true, 40, 20.0, 1e-6);
  EXPECT_FALSE(never.stopped);
  EXPECT_EQ(never.max_landmarks_seen, 0);
  EXPECT_LT(std::abs(never.final_td_error_s), 0.5e-3);
  const SlamRun settled = RunRoom(true, 40, 20.0, 1e-3);
  ExpectSound(settled, 40);
}

TEST(SlamMode, InvalidSlamOptionsAreRejected) {
  CameraImuCalibration c;
  c.intrinsics = sim::ScenarioConfig("lm-room").camera.intrinsics;
  ImuNoise n;
  n.gyro_noise_density = n.accel_noise_density = 1e-3;
  n.gyro_random_walk = n.accel_random_walk = 1e-4;
  n.rate_hz = 100;
  EstimatorOptions o;
  o.mode = FilterMode::kSlam;
  o.slam.max_init_relative_sigma = -0.1;
  EXPECT_THROW(Estimator(o, c, n), InputError);
}

}  // namespace
}  // namespace tdvio

// The streaming estimator (tdvio/pipeline/streaming_estimator.h) against the deterministic
// replay (RunReplay, the oracle): fed from producer threads of their own, it must give the
// same estimate after every frame when nothing is dropped (simulated lm-map, and the real
// recording data/euroc_imu_april); under a stress of 1 kHz IMU and 30 Hz frames faster than
// real time it loses no IMU sample and drops frames only oldest-first, counted; bad input is
// rejected by cause and leaves the results of the clean input unchanged.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "pipeline/replay.h"
#include "pipeline/image_frontend.h"
#include "sim/landmark_layout.h"
#include "sim/render_scene.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"
#include "sim/trajectory.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

// ---- Set-ups: the same estimator configuration for both paths ----------------------------

struct RunSetup {
  EstimatorOptions options;
  CameraImuCalibration guess;
  ImuNoise noise;
  LandmarkFrame landmark_frame = LandmarkFrame::kWorld;
  bool gt_init = false;
  GroundTruthSample gt0;
};

sim::SimulatedRun SimRun(double duration_s, double imu_hz = 100.0, double camera_hz = 10.0) {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-map");
  cfg.duration_s = duration_s;
  cfg.imu.rate_hz = imu_hz;
  cfg.camera.rate_hz = camera_hz;
  return sim::Simulate(cfg, /*seed=*/11);
}

/// lm-map (td = 30 ms) from a guess 10 ms off in td, 1 deg and 1 cm off in the extrinsics.
RunSetup SimSetup(const sim::SimulatedRun& run) {
  RunSetup s;
  s.options.mode = FilterMode::kMap;
  s.options.init.mode = InitMode::kGroundTruth;
  s.options.update.pixel_sigma_px = run.truth.pixel_noise_px;
  s.options.propagation.gravity_mps2 = run.truth.gravity_mps2;
  s.guess = run.truth.calib;
  s.guess.td_s -= 0.010;
  s.guess.q_C_I = (Eigen::Quaterniond(Eigen::AngleAxisd(
                       1.0 * kPi / 180.0, Eigen::Vector3d(1, -1, 0.5).normalized())) *
                   run.truth.calib.q_C_I)
                      .normalized();
  s.guess.p_C_I += Eigen::Vector3d(0.01, -0.01, 0.005);
  s.noise = run.truth.noise;
  s.gt_init = true;
  EXPECT_TRUE(InterpolateGroundTruth(run.dataset.groundtruth, run.dataset.frames.front().t_ns,
                                     &s.gt0));
  return s;
}

/// data/euroc_imu_april: board mode from the demo's perturbed guess (5 deg, 5 cm, td = 0).
RunSetup EurocSetup(const std::string& dir) {
  RunSetup s;
  bool has_T = false;
  s.guess = LoadKalibrCamchain(dir + "/initial-camchain-imucam.yaml", "cam0", &has_T);
  EXPECT_TRUE(has_T);
  s.noise = LoadKalibrImu(dir + "/imu.yaml");
  s.landmark_frame = LandmarkFrame::kBoard;
  return s;
}

ReplayResult Deterministic(const Dataset& ds, const RunSetup& s) {
  Estimator est(s.options, s.guess, s.noise);
  est.SetMapLandmarks(ds.landmarks, s.landmark_frame);
  if (s.gt_init) est.SetGroundTruthInit(s.gt0);
  return RunReplay(ds, &est);
}

std::unique_ptr<StreamingEstimator> MakeStreaming(const Dataset& ds, const RunSetup& s,
                                                  const StreamingOptions& so) {
  auto st = std::make_unique<StreamingEstimator>(so, s.options, s.guess, s.noise);
  st->SetMapLandmarks(ds.landmarks, s.landmark_frame);
  if (s.gt_init) st->SetGroundTruthInit(s.gt0);
  return st;
}

/// Feeds the dataset from two producer threads (IMU, frames), as fast as they go or at
/// `speedup` x real time, then Stop(kDrain).
void FeedFromTwoThreads(const Dataset& ds, StreamingEstimator* st, double speedup = 0) {
  const auto wall0 = std::chrono::steady_clock::now();
  auto pace = [&](int64_t t_ns) {
    if (speedup <= 0) return;
    std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(static_cast<int64_t>(
                                              (t_ns - ds.imu.front().t_ns) / speedup)));
  };
  st->Start();
  std::thread imu([&] {
    for (const ImuSample& s : ds.imu) {
      pace(s.t_ns);
      EXPECT_TRUE(st->AddImu(s));
    }
  });
  std::thread frames([&] {
    for (const CameraFrame& f : ds.frames) {
      pace(f.t_ns);
      EXPECT_TRUE(st->AddFeatures(f.t_ns, f.features));
    }
  });
  imu.join();
  frames.join();
  st->Stop(StreamingEstimator::StopMode::kDrain);
}

std::vector<StreamOutput> WithEstimate(const std::vector<StreamOutput>& outs) {
  std::vector<StreamOutput> r;
  for (const StreamOutput& o : outs) {
    if (o.has_estimate) r.push_back(o);
  }
  return r;
}

/// Every record of the deterministic run has its twin among the streaming outputs, in the
/// same order, with the same status and estimate (to 1e-9 in every component of the state
/// and of the sigmas).
void ExpectSameEstimates(const ReplayResult& det, const std::vector<StreamOutput>& outs) {
  const std::vector<StreamOutput> est = WithEstimate(outs);
  if (est.size() != det.records.size()) {
    std::map<std::string, int> why;
    for (const StreamOutput& o : outs) {
      if (!o.has_estimate) ++why[FrameStatusName(o.frame.status) + ": " + o.frame.message.substr(0, 60)];
    }
    for (const auto& w : why) ADD_FAILURE() << w.second << " x " << w.first;
  }
  ASSERT_EQ(est.size(), det.records.size());
  ASSERT_GT(est.size(), 10u);
  int64_t differing = 0;
  double worst_td = 0, worst_p = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const ReplayRecord& a = det.records[i];
    const StreamOutput& b = est[i];
    ASSERT_EQ(a.t_cam_ns, b.frame.t_cam_ns) << "record " << i;
    EXPECT_EQ(a.status, b.frame.status) << "record " << i;
    const EstimateSnapshot& x = a.estimate;
    const EstimateSnapshot& y = b.estimate;
    EXPECT_EQ(x.t_ns, y.t_ns) << "record " << i << " of " << est.size();
    const double dtd = std::abs(x.td_s - y.td_s);
    const double dp = (x.p_G_I - y.p_G_I).norm();
    worst_td = std::max(worst_td, dtd);
    worst_p = std::max(worst_p, dp);
    const bool same = dtd <= 1e-9 && dp <= 1e-9 && (x.v_G_I - y.v_G_I).norm() <= 1e-9 &&
                      x.q_G_I.angularDistance(y.q_G_I) <= 1e-9 &&
                      x.q_C_I.angularDistance(y.q_C_I) <= 1e-9 &&
                      (x.p_C_I - y.p_C_I).norm() <= 1e-9 &&
                      (x.P - y.P).cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + x.P.cwiseAbs().maxCoeff());
    differing += same ? 0 : 1;
  }
  EXPECT_EQ(differing, 0) << "of " << est.size() << " estimates; worst |dtd| " << worst_td
                          << " s, |dp| " << worst_p << " m";
  EXPECT_NEAR(est.back().estimate.td_s, det.records.back().estimate.td_s, 1e-9);
}

/// No frame dropped, the IMU queue never full, and the replay's order exactly.
StreamingOptions Lossless(const Dataset& ds) {
  StreamingOptions so;
  so.frame_policy = FramePolicy::kBlock;
  so.imu_queue_capacity = static_cast<int>(ds.imu.size()) + 1;
  so.max_imu_lead_s = 0.0;
  return so;
}

// ---- Agreement with the deterministic replay ---------------------------------------------

TEST(StreamingEstimator, TwoProducerThreadsAgreeWithTheDeterministicReplayOnLmMap) {
  const sim::SimulatedRun run = SimRun(20.0);
  const RunSetup s = SimSetup(run);
  const ReplayResult det = Deterministic(run.dataset, s);
  ASSERT_FALSE(det.stopped) << det.stop_reason;

  auto st = MakeStreaming(run.dataset, s, Lossless(run.dataset));
  FeedFromTwoThreads(run.dataset, st.get());
  const std::vector<StreamOutput> outs = st->Drain();
  ExpectSameEstimates(det, outs);
  // One output per frame, nothing dropped or rejected, every IMU sample fed.
  const StreamingStatus status = st->Status();
  EXPECT_EQ(status.error, "");
  EXPECT_EQ(outs.size(), run.dataset.frames.size());
  EXPECT_EQ(status.frames_dropped_queue_full, 0);
  EXPECT_EQ(status.imu_fed, static_cast<int64_t>(run.dataset.imu.size()));
  EXPECT_EQ(status.estimator.imu_accepted, det.counters.imu_accepted);
  EXPECT_EQ(status.estimator.frames_used, det.counters.frames_used);
  // The truth is met as well: td within 3 sigma of 30 ms.
  const EstimateSnapshot e = WithEstimate(outs).back().estimate;
  EXPECT_LT(std::abs(e.td_s - run.truth.calib.td_s), 3 * e.sigma_td_s());
  // Latest() is the last output with an estimate.
  ASSERT_TRUE(st->Latest().has_value());
  EXPECT_EQ(st->Latest()->frame.t_cam_ns, WithEstimate(outs).back().frame.t_cam_ns);
}

// With the live defaults (IMU up to 2 s ahead of the newest frame) and producers paced as
// live sensors are (here 10x real time) the filter goes through the same states: the final
// estimate is the replay's. (Unpaced, the IMU producer may outrun the frames by more than
// the IMU queue: what the lossless replay options are for.)
TEST(StreamingEstimator, LiveDefaultsEndInTheReplaysFinalState) {
  const sim::SimulatedRun run = SimRun(20.0);
  const RunSetup s = SimSetup(run);
  const ReplayResult det = Deterministic(run.dataset, s);
  StreamingOptions so;
  so.frame_policy = FramePolicy::kBlock;  // nothing dropped
  auto st = MakeStreaming(run.dataset, s, so);
  FeedFromTwoThreads(run.dataset, st.get(), /*speedup=*/10.0);
  const std::vector<StreamOutput> est = WithEstimate(st->Drain());
  ASSERT_EQ(est.size(), det.records.size());
  EXPECT_NEAR(est.back().estimate.td_s, det.records.back().estimate.td_s, 1e-9);
  EXPECT_LT((est.back().estimate.p_G_I - det.records.back().estimate.p_G_I).norm(), 1e-9);
}

TEST(StreamingEstimator, RealEurocImuAprilAgreesWithTheDeterministicReplay) {
  const std::string dir = testing::RepoDataPath("euroc_imu_april");
  const Dataset ds = ReadDataset(dir);
  const RunSetup s = EurocSetup(dir);
  const ReplayResult det = Deterministic(ds, s);
  ASSERT_FALSE(det.stopped) << det.stop_reason;
  ASSERT_GT(det.counters.frames_used, 1000);

  auto st = MakeStreaming(ds, s, Lossless(ds));
  FeedFromTwoThreads(ds, st.get());
  const std::vector<StreamOutput> outs = st->Drain();
  ExpectSameEstimates(det, outs);
  EXPECT_EQ(st->Status().error, "");
  EXPECT_EQ(outs.size(), ds.frames.size());
  std::cerr << "euroc imu_april streamed: final td " << WithEstimate(outs).back().estimate.td_s * 1e3
            << " ms, deterministic " << det.records.back().estimate.td_s * 1e3 << " ms\n";
}

// The OpenVINS corridor (MSCKF, true td = +25 ms: frames wait for the IMU), 60 s of it.
TEST(StreamingEstimator, OpenVinsCorridorAgreesWithTheDeterministicReplay) {
  TDVIO_SHARED_DATA_OR_RETURN(dir, "openvins_sim_corridor_td25");
  Dataset ds = ReadDataset(dir);
  const int64_t t_end = ds.frames.front().t_ns + SecondsToNs(60.0);
  ds.imu.erase(std::remove_if(ds.imu.begin(), ds.imu.end(),
                              [&](const ImuSample& x) { return x.t_ns > t_end; }),
               ds.imu.end());
  ds.frames.erase(std::remove_if(ds.frames.begin(), ds.frames.end(),
                                 [&](const CameraFrame& f) { return f.t_ns > t_end; }),
                  ds.frames.end());
  RunSetup s;
  s.options.mode = FilterMode::kMsckf;
  s.options.init.mode = InitMode::kGroundTruth;
  s.guess = LoadKalibrCamchain(std::string(TDVIO_SOURCE_DIR) +
                               "/config/camchains/openvins_corridor_1deg_2cm.yaml");
  s.noise = LoadKalibrImu(dir + "/imu.yaml");
  s.gt_init = true;
  s.gt0 = GroundTruthInitSample(ds, s.guess.td_s, dir);
  ds.landmarks.clear();  // for evaluation only; the MSCKF does not take them
  Estimator est(s.options, s.guess, s.noise);
  est.SetGroundTruthInit(s.gt0);
  const ReplayResult det = RunReplay(ds, &est);
  ASSERT_FALSE(det.stopped) << det.stop_reason;

  StreamingEstimator st(Lossless(ds), s.options, s.guess, s.noise);
  st.SetGroundTruthInit(s.gt0);
  FeedFromTwoThreads(ds, &st);
  ExpectSameEstimates(det, st.Drain());
  EXPECT_EQ(st.Status().error, "");
}

// ---- Images: the front-end thread ------------------------------------------------------

// ks-board1 (td = 25 ms) rendered in memory, 5 s: images through AddImage and the AprilGrid
// front-end thread give the estimates of the deterministic replay whose frames the same
// front end prepared; a wrong-size image is refused by the front end and counted.
TEST(StreamingEstimator, ImagesThroughTheAprilGridFrontEndAgreeWithTheReplay) {
  sim::SimulationConfig cfg = sim::ScenarioConfig("ks-board1");
  cfg.duration_s = 5.0;
  const uint64_t seed = 3;
  sim::SimulatedRun run = sim::Simulate(cfg, seed);
  const sim::ImageRenderer renderer = sim::MakeScenarioRenderer(cfg, seed);
  const sim::Trajectory trajectory(cfg.trajectory);
  Dataset& ds = run.dataset;
  std::vector<cv::Mat> images;
  for (size_t k = 0; k < ds.frames.size(); ++k) {
    images.push_back(sim::RenderFrame(renderer, trajectory, cfg, seed, k));
    ds.frames[k].features.clear();  // the front end's, not the simulator's
  }
  ASSERT_GE(images.size(), 60u);
  const AprilGridTarget target = sim::BoardTarget(cfg.landmarks);
  ds.landmarks = target.CornerLandmarks();
  RunSetup s;
  s.guess = run.truth.calib;
  s.guess.td_s -= 0.010;
  s.noise = run.truth.noise;
  s.options.propagation.gravity_mps2 = run.truth.gravity_mps2;
  s.landmark_frame = LandmarkFrame::kBoard;

  // The oracle: the replay with the same front end preparing each frame from its image.
  ImageFrontend frontend(s.guess.intrinsics, target);
  std::map<int64_t, size_t> image_of;
  for (size_t k = 0; k < ds.frames.size(); ++k) image_of[ds.frames[k].t_ns] = k;
  ReplayOptions ro;
  ro.prepare_frame = [&](CameraFrame* f, std::string* why) {
    return frontend.ProcessImage(images[image_of.at(f->t_ns)], f, why);
  };
  Estimator est(s.options, s.guess, s.noise);
  est.SetMapLandmarks(ds.landmarks, LandmarkFrame::kBoard);
  const ReplayResult det = RunReplay(ds, &est, ro);
  ASSERT_FALSE(det.stopped) << det.stop_reason;
  ASSERT_GT(det.counters.frames_used, 40);

  StreamingEstimator st(Lossless(ds), s.options, s.guess, s.noise);
  st.SetMapLandmarks(ds.landmarks, LandmarkFrame::kBoard);
  st.SetImageFrontend(StreamingEstimator::ImageFrontendKind::kAprilGrid, target);
  st.Start();
  std::thread imu([&] {
    for (const ImuSample& x : ds.imu) EXPECT_TRUE(st.AddImu(x));
  });
  std::thread camera([&] {
    for (size_t k = 0; k < images.size(); ++k) EXPECT_TRUE(st.AddImage(ds.frames[k].t_ns, images[k]));
  });
  imu.join();
  camera.join();
  st.Stop(StreamingEstimator::StopMode::kDrain);
  ExpectSameEstimates(det, st.Drain());
  const StreamingStatus x = st.Status();
  EXPECT_EQ(x.images_accepted, static_cast<int64_t>(images.size()));
  EXPECT_EQ(x.images_processed, static_cast<int64_t>(images.size()));
  EXPECT_EQ(x.images_dropped_queue_full, 0);
  EXPECT_GT(x.frontend_ms_mean, 0.0);
  EXPECT_EQ(x.error, "");

  // Bad images: not gray, out of order, and (after a Reset) one of the wrong size.
  st.Reset();
  st.Start();
  EXPECT_FALSE(st.AddImage(ds.frames[0].t_ns, cv::Mat(480, 752, CV_8UC3, cv::Scalar(0))));
  EXPECT_TRUE(st.AddImage(ds.frames[1].t_ns, cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))));
  EXPECT_FALSE(st.AddImage(ds.frames[0].t_ns, images[0]));
  st.Stop(StreamingEstimator::StopMode::kDrain);
  const StreamingStatus y = st.Status();
  EXPECT_EQ(y.images_rejected_format, 1);
  EXPECT_EQ(y.images_rejected_out_of_order, 1);
  EXPECT_EQ(y.images_refused_by_frontend, 1);
  EXPECT_EQ(y.frames_accepted, 0);
  // Without a front end, AddImage is a usage error.
  StreamingEstimator plain(Lossless(ds), s.options, s.guess, s.noise);
  EXPECT_THROW(plain.AddImage(ds.frames[0].t_ns, images[0]), InputError);
}

// ---- Stress ---------------------------------------------------------------------------

// A simulated minute, 1 kHz IMU and 30 Hz frames, producers on their own threads at 20x real
// time, and a consumer (the callback) slow enough that the filter falls behind: every IMU
// sample reaches the filter; frames are dropped, oldest first, only at the full frame queue,
// and each drop is counted; the state stays finite.
TEST(StreamingEstimator, StressLosesNoImuSampleAndCountsEveryFrameDrop) {
  const sim::SimulatedRun run = SimRun(60.0, 1000.0, 30.0);
  const RunSetup s = SimSetup(run);
  const Dataset& ds = run.dataset;
  ASSERT_GE(ds.imu.size(), 59000u);
  ASSERT_GE(ds.frames.size(), 1700u);

  StreamingOptions so;
  so.frame_policy = FramePolicy::kDropOldest;
  so.frame_queue_capacity = 2;
  so.imu_queue_capacity = 200;  // small: the IMU producer meets the full queue and blocks
  auto st = MakeStreaming(ds, s, so);
  std::vector<int64_t> seen;  // the callback's outputs (filter thread only)
  std::atomic<std::thread::id> callback_thread{};
  st->SetOutputCallback([&](const StreamOutput& o) {
    callback_thread = std::this_thread::get_id();
    seen.push_back(o.frame.t_cam_ns);
    std::this_thread::sleep_for(std::chrono::milliseconds(4));  // a slow consumer
  });
  st->Start();
  const double speedup = 20.0;
  const auto wall0 = std::chrono::steady_clock::now();
  const int64_t t0 = ds.imu.front().t_ns;
  auto pace = [&](int64_t t_ns) {
    std::this_thread::sleep_until(
        wall0 + std::chrono::nanoseconds(static_cast<int64_t>((t_ns - t0) / speedup)));
  };
  std::atomic<int64_t> imu_ok{0}, frames_ok{0};
  std::thread imu([&] {
    for (const ImuSample& x : ds.imu) {
      pace(x.t_ns);
      imu_ok += st->AddImu(x) ? 1 : 0;
    }
  });
  std::thread frames([&] {
    for (const CameraFrame& f : ds.frames) {
      pace(f.t_ns);
      frames_ok += st->AddFeatures(f.t_ns, f.features) ? 1 : 0;
    }
  });
  std::thread observer([&] {  // Status() and Latest() while it runs
    for (int i = 0; i < 50; ++i) {
      const StreamingStatus x = st->Status();
      EXPECT_LE(x.frame_queue_depth, 2u);
      EXPECT_LE(x.imu_queue_depth, 200u);
      (void)st->Latest();
      (void)st->LatestImuRate();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  imu.join();
  frames.join();
  observer.join();
  st->Stop(StreamingEstimator::StopMode::kDrain);

  const StreamingStatus x = st->Status();
  EXPECT_EQ(x.error, "");
  // No IMU sample lost: accepted, fed to and accepted by the filter, all of them.
  EXPECT_EQ(imu_ok.load(), static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(x.imu_accepted, static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(x.imu_fed, static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(x.estimator.imu_accepted, static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(x.imu_discarded_on_stop, 0);
  // Frames: every one accepted; those not fed were dropped at the full queue, counted.
  EXPECT_EQ(frames_ok.load(), static_cast<int64_t>(ds.frames.size()));
  EXPECT_EQ(x.frames_accepted, static_cast<int64_t>(ds.frames.size()));
  EXPECT_GT(x.frames_dropped_queue_full, 0) << "the slow consumer should make the filter fall behind";
  EXPECT_EQ(x.frames_fed + x.frames_dropped_queue_full, x.frames_accepted);
  EXPECT_EQ(x.outputs, x.frames_fed);
  // The callback ran on the filter thread, once per output, in frame order.
  EXPECT_NE(callback_thread.load(), std::this_thread::get_id());
  ASSERT_EQ(static_cast<int64_t>(seen.size()), x.outputs);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(std::set<int64_t>(seen.begin(), seen.end()).size(), seen.size());
  // Oldest-first: the newest frame is never the one dropped, so the last frame is output.
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), ds.frames.back().t_ns);
  // The state is not corrupted: the last estimate is finite. (How well it tracks depends on
  // how many frames the machine let through, so it is not asserted here.)
  ASSERT_TRUE(st->Latest().has_value());
  const EstimateSnapshot e = st->Latest()->estimate;
  EXPECT_TRUE(e.p_G_I.allFinite() && e.q_G_I.coeffs().allFinite() && std::isfinite(e.td_s) &&
              e.covariance_finite && e.P.allFinite());
  std::cerr << "stress: " << x.frames_fed << " frames fed, " << x.frames_dropped_queue_full
            << " dropped at the full queue; camera latency p50 " << x.camera_latency.p50_ms
            << " ms (not a speed claim)\n";
}

// ---- Bad input -----------------------------------------------------------------------

TEST(StreamingEstimator, BadInputIsRejectedByCauseAndChangesNothing) {
  const sim::SimulatedRun run = SimRun(20.0);
  const RunSetup s = SimSetup(run);
  const Dataset& ds = run.dataset;
  auto clean = MakeStreaming(ds, s, Lossless(run.dataset));
  FeedFromTwoThreads(ds, clean.get());
  const std::vector<StreamOutput> clean_outs = clean->Drain();

  auto st = MakeStreaming(ds, s, Lossless(run.dataset));
  EXPECT_FALSE(st->AddImu(ds.imu.front()));  // before Start
  EXPECT_FALSE(st->AddFeatures(ds.frames.front().t_ns, ds.frames.front().features));
  st->Start();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::thread imu([&] {
    for (size_t i = 0; i < ds.imu.size(); ++i) {
      EXPECT_TRUE(st->AddImu(ds.imu[i]));
      if (i == 100) {
        ImuSample bad = ds.imu[i + 1];
        bad.a_I_mps2.x() = nan;
        EXPECT_FALSE(st->AddImu(bad));           // NaN
        EXPECT_FALSE(st->AddImu(ds.imu[i]));     // duplicate stamp
        EXPECT_FALSE(st->AddImu(ds.imu[i - 5])); // out of order
      }
    }
  });
  std::thread frames([&] {
    for (size_t i = 0; i < ds.frames.size(); ++i) {
      const CameraFrame& f = ds.frames[i];
      EXPECT_TRUE(st->AddFeatures(f.t_ns, f.features));
      if (i == 30) {
        std::vector<FeatureObservation> bad = ds.frames[i + 1].features;
        ASSERT_FALSE(bad.empty());
        bad.front().uv_px.y() = nan;
        EXPECT_FALSE(st->AddFeatures(ds.frames[i + 1].t_ns, bad));          // NaN
        EXPECT_FALSE(st->AddFeatures(f.t_ns, f.features));                  // duplicate
        EXPECT_FALSE(st->AddFeatures(ds.frames[i - 2].t_ns, f.features));   // out of order
      }
    }
  });
  imu.join();
  frames.join();
  st->Stop(StreamingEstimator::StopMode::kDrain);
  EXPECT_FALSE(st->AddImu(ds.imu.back()));  // after Stop

  const StreamingStatus x = st->Status();
  EXPECT_EQ(x.imu_rejected_non_finite, 1);
  EXPECT_EQ(x.imu_rejected_duplicate, 1);
  EXPECT_EQ(x.imu_rejected_out_of_order, 1);
  EXPECT_EQ(x.imu_rejected_not_running, 2);
  EXPECT_EQ(x.frames_rejected_non_finite, 1);
  EXPECT_EQ(x.frames_rejected_duplicate, 1);
  EXPECT_EQ(x.frames_rejected_out_of_order, 1);
  EXPECT_EQ(x.frames_rejected_not_running, 1);
  EXPECT_EQ(x.imu_accepted, static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(x.frames_accepted, static_cast<int64_t>(ds.frames.size()));
  EXPECT_EQ(x.error, "");
  // Nothing of it reached the filter: the outputs are the clean run's.
  const std::vector<StreamOutput> outs = st->Drain();
  ASSERT_EQ(outs.size(), clean_outs.size());
  for (size_t i = 0; i < outs.size(); ++i) {
    ASSERT_EQ(outs[i].frame.t_cam_ns, clean_outs[i].frame.t_cam_ns);
    ASSERT_EQ(outs[i].has_estimate, clean_outs[i].has_estimate);
    if (!outs[i].has_estimate) continue;
    EXPECT_EQ(outs[i].estimate.td_s, clean_outs[i].estimate.td_s) << "frame " << i;
    EXPECT_EQ(outs[i].estimate.p_G_I, clean_outs[i].estimate.p_G_I) << "frame " << i;
  }
}

// ---- IMU-rate output, control, options ----------------------------------------------------

/// One producer in stamp order at `speedup` x real time (the filter keeps up): the frames
/// stamped before each IMU sample, then the sample; after each sample, `after_imu(i)` checks
/// what it produced (false: a failure, stop). Call it in ASSERT_NO_FATAL_FAILURE.
void FeedInStampOrder(const Dataset& ds, StreamingEstimator* st, double speedup,
                      const std::function<bool(size_t)>& after_imu) {
  const auto wall0 = std::chrono::steady_clock::now();
  size_t f = 0;
  for (size_t i = 0; i < ds.imu.size(); ++i) {
    while (f < ds.frames.size() && ds.frames[f].t_ns < ds.imu[i].t_ns) {
      ASSERT_TRUE(st->AddFeatures(ds.frames[f].t_ns, ds.frames[f].features));
      ++f;
    }
    std::this_thread::sleep_until(wall0 + std::chrono::nanoseconds(static_cast<int64_t>(
                                              (ds.imu[i].t_ns - ds.imu.front().t_ns) / speedup)));
    ASSERT_TRUE(st->AddImu(ds.imu[i]));
    if (!after_imu(i)) return;
  }
}

// The IMU-rate state is at the newest IMU stamp itself (never shifted by td), propagated from
// the latest camera-rate estimate, and close to the truth there.
TEST(StreamingEstimator, ImuRateStateIsAtTheNewestImuStampAndNearTheTruth) {
  const sim::SimulatedRun run = SimRun(20.0);
  const RunSetup s = SimSetup(run);
  const Dataset& ds = run.dataset;
  auto st = MakeStreaming(ds, s, Lossless(run.dataset));
  EXPECT_FALSE(st->LatestImuRate().valid);
  st->Start();
  // Polling the IMU-rate state after every IMU sample.
  int64_t checked = 0;
  double worst_dp = 0;
  ASSERT_NO_FATAL_FAILURE(FeedInStampOrder(ds, st.get(), 10.0, [&](size_t i) {
    const ImuRateState x = st->LatestImuRate();
    if (!x.valid) return true;
    EXPECT_EQ(x.t_ns, ds.imu[i].t_ns);  // the sample's own stamp
    EXPECT_LE(x.base_t_ns, x.t_ns);
    if (x.t_ns != ds.imu[i].t_ns || x.base_t_ns > x.t_ns) return false;
    GroundTruthSample g;
    if (!InterpolateGroundTruth(ds.groundtruth, x.t_ns, &g)) return true;
    worst_dp = std::max(worst_dp, (x.p_G_I - g.p_G_I).norm());
    ++checked;
    return true;
  }));
  st->Stop(StreamingEstimator::StopMode::kDrain);
  EXPECT_GT(checked, static_cast<int64_t>(ds.imu.size()) / 2);
  EXPECT_LT(worst_dp, 0.3);
  const ImuRateState last = st->LatestImuRate();
  ASSERT_TRUE(last.valid);
  EXPECT_EQ(last.t_ns, ds.imu.back().t_ns);
  EXPECT_EQ(last.base_t_ns, st->Latest()->estimate.t_ns);
  EXPECT_GT(st->Status().imu_rate_latency.count, 0);
  std::cerr << "IMU-rate: worst |dp| against the truth " << worst_dp << " m over " << checked
            << " states\n";
}

TEST(StreamingEstimator, ImuRateCallbackRunsOnTheProducersThreadOncePerValidState) {
  const sim::SimulatedRun run = SimRun(10.0);
  const RunSetup s = SimSetup(run);
  const Dataset& ds = run.dataset;
  auto st = MakeStreaming(ds, s, Lossless(ds));
  std::vector<int64_t> stamps;
  std::vector<std::thread::id> threads;
  int64_t polled_in_callback = 0;
  st->SetImuRateCallback([&](const ImuRateState& x) {
    threads.push_back(std::this_thread::get_id());
    EXPECT_TRUE(x.valid);
    stamps.push_back(x.t_ns);
    if (st->LatestImuRate().valid) ++polled_in_callback;  // results may be read from it
  });
  st->Start();
  int64_t calls = 0;
  size_t before = 0;  // calls made before the sample (callbacks run only inside AddImu)
  ASSERT_NO_FATAL_FAILURE(FeedInStampOrder(ds, st.get(), 10.0, [&](size_t i) {
    EXPECT_LE(stamps.size(), before + 1) << "sample " << i;  // at most once per sample
    if (stamps.size() > before + 1) return false;
    if (stamps.size() == before + 1) {
      ++calls;
      EXPECT_EQ(stamps.back(), ds.imu[i].t_ns) << "sample " << i;  // that sample's state
      if (stamps.back() != ds.imu[i].t_ns) return false;
    }
    before = stamps.size();
    return true;
  }));
  st->Stop(StreamingEstimator::StopMode::kDrain);
  EXPECT_GT(calls, static_cast<int64_t>(ds.imu.size()) / 2);
  EXPECT_EQ(polled_in_callback, calls);
  for (const std::thread::id& t : threads) ASSERT_EQ(t, std::this_thread::get_id());
  EXPECT_TRUE(st->Status().error.empty()) << st->Status().error;
  // Configuration while running is refused.
  st->Start();
  EXPECT_THROW(st->SetImuRateCallback(nullptr), InputError);
  st->Stop();
}

TEST(StreamingEstimator, AThrowingImuRateCallbackIsReportedAndTheSamplesStayAccepted) {
  const sim::SimulatedRun run = SimRun(4.0);
  const RunSetup s = SimSetup(run);
  auto st = MakeStreaming(run.dataset, s, Lossless(run.dataset));
  int calls = 0;
  st->SetImuRateCallback([&](const ImuRateState&) {
    ++calls;
    throw std::runtime_error("consumer failed");
  });
  FeedFromTwoThreads(run.dataset, st.get(), /*speedup=*/10.0);  // paced: the filter keeps up
  const StreamingStatus x = st->Status();
  EXPECT_GT(calls, 0);
  EXPECT_NE(x.error.find("IMU-rate callback: consumer failed"), std::string::npos) << x.error;
  EXPECT_EQ(x.imu_accepted, static_cast<int64_t>(run.dataset.imu.size()));
  EXPECT_EQ(x.outputs, static_cast<int64_t>(run.dataset.frames.size()));  // the filter carried on
}

TEST(StreamingEstimator, ResetStartsOverWithTheSameResults) {
  const sim::SimulatedRun run = SimRun(8.0);
  const RunSetup s = SimSetup(run);
  auto st = MakeStreaming(run.dataset, s, Lossless(run.dataset));
  FeedFromTwoThreads(run.dataset, st.get());
  const std::vector<StreamOutput> first = st->Drain();
  ASSERT_FALSE(WithEstimate(first).empty());
  st->Reset();
  EXPECT_EQ(st->Status().outputs, 0);
  EXPECT_FALSE(st->Latest().has_value());
  FeedFromTwoThreads(run.dataset, st.get());  // the same stamps again: accepted after Reset
  const std::vector<StreamOutput> second = st->Drain();
  ASSERT_EQ(second.size(), first.size());
  EXPECT_EQ(WithEstimate(second).back().estimate.td_s, WithEstimate(first).back().estimate.td_s);
}

TEST(StreamingEstimator, StopDiscardThrowsAwayWhatIsQueuedAndJoins) {
  const sim::SimulatedRun run = SimRun(8.0);
  const RunSetup s = SimSetup(run);
  StreamingOptions so;
  so.frame_queue_capacity = 1000;
  auto st = MakeStreaming(run.dataset, s, so);
  // The frames wait in the queue for IMU data that never come; Stop(kDiscard) drops them.
  st->Start();
  for (const CameraFrame& f : run.dataset.frames) ASSERT_TRUE(st->AddFeatures(f.t_ns, f.features));
  st->Stop(StreamingEstimator::StopMode::kDiscard);
  const StreamingStatus x = st->Status();
  EXPECT_FALSE(x.running);
  EXPECT_EQ(x.frames_discarded_on_stop, static_cast<int64_t>(run.dataset.frames.size()));
  EXPECT_EQ(x.frames_fed, 0);
  EXPECT_EQ(x.outputs, 0);
}

TEST(StreamingEstimator, ControlCallsFromTheCallbackThrowAndAreReported) {
  const sim::SimulatedRun run = SimRun(4.0);
  const RunSetup s = SimSetup(run);
  auto st = MakeStreaming(run.dataset, s, Lossless(run.dataset));
  st->SetOutputCallback([&](const StreamOutput&) { st->Stop(); });
  FeedFromTwoThreads(run.dataset, st.get());
  const StreamingStatus x = st->Status();
  EXPECT_NE(x.error.find("called from the output callback"), std::string::npos) << x.error;
  EXPECT_EQ(x.outputs, static_cast<int64_t>(run.dataset.frames.size()));  // it carried on
  // Configuration while running is refused.
  st->Start();
  EXPECT_THROW(st->SetOutputCallback(nullptr), InputError);
  st->Stop();
}

TEST(StreamingOptions, ValidateNamesTheKeyAndTheConstructorRefuses) {
  StreamingOptions o;
  EXPECT_EQ(o.validate(), "");
  o.imu_queue_capacity = 0;
  EXPECT_NE(o.validate().find("imu_queue_capacity"), std::string::npos) << o.validate();
  StreamingOptions h;
  h.imu_rate_horizon_s = -1;
  EXPECT_NE(h.validate().find("imu_rate_horizon_s"), std::string::npos) << h.validate();
  const sim::SimulatedRun run = SimRun(2.0);
  const RunSetup s = SimSetup(run);
  EXPECT_THROW(StreamingEstimator(o, s.options, s.guess, s.noise), InputError);
}

}  // namespace
}  // namespace tdvio

// RunStreamedReplay (pipeline/streamed_replay.h): a dataset through the StreamingEstimator
// from two producer threads, gathered into a ReplayResult. As fast as the filter goes it is
// the deterministic replay's result, frame for frame; a frame the front end refuses is in
// the result's frames with the reason; a bad rate is refused.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "pipeline/replay.h"
#include "pipeline/streamed_replay.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

struct Fixture {
  sim::SimulatedRun run;
  EstimatorOptions options;
  GroundTruthSample g0;
};

Fixture Make() {
  Fixture f;
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-map");
  cfg.duration_s = 10.0;
  f.run = sim::Simulate(cfg, 3);
  f.options.mode = FilterMode::kMap;
  f.options.init.mode = InitMode::kGroundTruth;
  f.options.update.pixel_sigma_px = f.run.truth.pixel_noise_px;
  f.options.propagation.gravity_mps2 = f.run.truth.gravity_mps2;
  EXPECT_TRUE(InterpolateGroundTruth(f.run.dataset.groundtruth, f.run.dataset.frames.front().t_ns,
                                     &f.g0));
  return f;
}

template <class E>
void Configure(const Fixture& f, E* e) {
  e->SetMapLandmarks(f.run.dataset.landmarks, LandmarkFrame::kWorld);
  e->SetGroundTruthInit(f.g0);
}

TEST(StreamedReplay, AsFastAsPossibleIsTheDeterministicReplay) {
  const Fixture f = Make();
  const Dataset& ds = f.run.dataset;
  Estimator est(f.options, f.run.truth.calib, f.run.truth.noise);
  Configure(f, &est);
  const ReplayResult det = RunReplay(ds, &est);

  StreamingEstimator st(StreamedReplayStreamingOptions(0.0, ds), f.options, f.run.truth.calib,
                        f.run.truth.noise);
  Configure(f, &st);
  int64_t last_progress = -1;
  StreamedReplayOptions o;
  o.on_progress = [&](int64_t done, int64_t) { last_progress = done; };
  const StreamedReplayResult sr = RunStreamedReplay(ds, &st, o);
  const ReplayResult& thr = sr.replay;
  EXPECT_EQ(last_progress, static_cast<int64_t>(ds.frames.size()));
  ASSERT_EQ(thr.frames.size(), det.frames.size());
  ASSERT_EQ(thr.records.size(), det.records.size());
  ASSERT_GT(thr.records.size(), 50u);
  for (size_t i = 0; i < thr.records.size(); ++i) {
    ASSERT_EQ(thr.records[i].t_cam_ns, det.records[i].t_cam_ns);
    EXPECT_EQ(thr.records[i].estimate.td_s, det.records[i].estimate.td_s) << i;
    EXPECT_EQ(thr.records[i].estimate.p_G_I, det.records[i].estimate.p_G_I) << i;
  }
  EXPECT_EQ(thr.counters.frames_used, det.counters.frames_used);
  EXPECT_EQ(thr.counters.imu_accepted, det.counters.imu_accepted);
  EXPECT_EQ(thr.frame_messages, det.frame_messages);
  EXPECT_FALSE(thr.stopped);
  EXPECT_EQ(sr.status.frames_dropped_queue_full, 0);
}

TEST(StreamedReplay, FrontEndRefusalsAreInTheFramesAndBadRatesRefused) {
  const Fixture f = Make();
  const Dataset& ds = f.run.dataset;
  StreamingEstimator st(StreamedReplayStreamingOptions(0.0, ds), f.options, f.run.truth.calib,
                        f.run.truth.noise);
  Configure(f, &st);
  StreamedReplayOptions o;
  const int64_t refused = ds.frames[40].t_ns;
  o.prepare_frame = [&](CameraFrame* fr, std::string* why) {
    if (fr->t_ns != refused) return true;
    *why = "test refusal";
    return false;
  };
  const ReplayResult r = RunStreamedReplay(ds, &st, o).replay;
  ASSERT_EQ(r.frames.size(), ds.frames.size());
  EXPECT_EQ(r.frames_dropped_by_frontend, 1);
  EXPECT_EQ(r.frames[40].t_cam_ns, refused);
  EXPECT_EQ(r.frames[40].status, FrameStatus::kDropped);
  EXPECT_EQ(r.frames[40].message, "front end: test refusal");

  StreamingEstimator st2(StreamedReplayStreamingOptions(0.0, ds), f.options, f.run.truth.calib,
                         f.run.truth.noise);
  StreamedReplayOptions bad;
  bad.rate = -1;
  EXPECT_THROW(RunStreamedReplay(ds, &st2, bad), InputError);
  bad.rate = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(RunStreamedReplay(ds, &st2, bad), InputError);
}

// Mode slam: the landmarks at the end of the input (what tdvio_replay writes to
// landmarks_estimated.csv) are the deterministic replay's, through the streaming
// estimator's Landmarks(); mid-run, Landmarks() is the filter's latest state.
TEST(StreamedReplay, SlamLandmarksAreTheDeterministicReplays) {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-room");
  cfg.duration_s = 6.0;
  const sim::SimulatedRun run = sim::Simulate(cfg, 5);
  const Dataset& ds = run.dataset;
  EstimatorOptions o;
  o.mode = FilterMode::kSlam;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = run.truth.pixel_noise_px;
  o.propagation.gravity_mps2 = run.truth.gravity_mps2;
  GroundTruthSample g0;
  ASSERT_TRUE(InterpolateGroundTruth(ds.groundtruth, ds.frames.front().t_ns, &g0));

  Estimator est(o, run.truth.calib, run.truth.noise);
  est.SetGroundTruthInit(g0);
  const ReplayResult det = RunReplay(ds, &est);

  StreamingEstimator st(StreamedReplayStreamingOptions(0.0, ds), o, run.truth.calib,
                        run.truth.noise);
  st.SetGroundTruthInit(g0);
  EXPECT_TRUE(st.Landmarks().empty());
  const ReplayResult thr = RunStreamedReplay(ds, &st, StreamedReplayOptions{}).replay;
  ASSERT_FALSE(det.stopped);
  ASSERT_GE(det.landmarks.size(), 10u);
  ASSERT_EQ(thr.landmarks.size(), det.landmarks.size());
  for (size_t i = 0; i < det.landmarks.size(); ++i) {
    EXPECT_EQ(thr.landmarks[i].feature_id, det.landmarks[i].feature_id) << i;
    EXPECT_EQ(thr.landmarks[i].p_G_f, det.landmarks[i].p_G_f) << i;
    EXPECT_EQ(thr.landmarks[i].P, det.landmarks[i].P) << i;
  }
  EXPECT_EQ(st.Landmarks().size(), det.landmarks.size());
  st.Reset();
  EXPECT_TRUE(st.Landmarks().empty());

  // Mid-run (read from the output callback: the step before the output's) the landmarks are
  // there too, never more than the cap.
  StreamingEstimator live(StreamedReplayStreamingOptions(0.0, ds), o, run.truth.calib,
                          run.truth.noise);
  live.SetGroundTruthInit(g0);
  size_t most = 0;
  live.SetOutputCallback([&](const StreamOutput&) { most = std::max(most, live.Landmarks().size()); });
  RunStreamedReplay(ds, &live, StreamedReplayOptions{});
  EXPECT_GT(most, 0u);
  EXPECT_LE(most, static_cast<size_t>(o.slam.max_landmarks));
}

}  // namespace
}  // namespace tdvio

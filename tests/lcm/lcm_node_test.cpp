// The node (src/lcm/lcm_node.h) on a short simulated stream over memq:// (in process): every
// message in, the estimator fed, every output published, corrupt messages counted by cause
// and skipped, and the final td that of the deterministic replay of the same data.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/io/dataset.h"
#include "lcm/lcm_node.h"
#include "lcm/messages.h"
#include "pipeline/replay.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

struct NodeSetup {
  sim::SimulatedRun run;
  EstimatorOptions options;
  CameraImuCalibration guess;
  GroundTruthSample gt0;
};

/// lm-map, 8 s (IMU 100 Hz, camera 10 Hz), from a guess 10 ms off in td and 1 deg / 1 cm off
/// in the extrinsics; map mode from the ground truth. kSlam: lm-room (its own rates), the
/// hybrid.
NodeSetup MakeSetup(FilterMode mode = FilterMode::kMap) {
  NodeSetup s;
  sim::SimulationConfig cfg = sim::ScenarioConfig(mode == FilterMode::kMap ? "lm-map" : "lm-room");
  cfg.duration_s = 8.0;
  if (mode == FilterMode::kMap) {
    cfg.imu.rate_hz = 100.0;
    cfg.camera.rate_hz = 10.0;
  }
  s.run = sim::Simulate(cfg, /*seed=*/5);
  s.options.mode = mode;
  s.options.init.mode = InitMode::kGroundTruth;
  s.options.update.pixel_sigma_px = s.run.truth.pixel_noise_px;
  s.options.propagation.gravity_mps2 = s.run.truth.gravity_mps2;
  s.guess = s.run.truth.calib;
  s.guess.td_s -= 0.010;
  s.guess.q_C_I = (Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 180.0,
                                                        Eigen::Vector3d(1, -1, 0.5).normalized())) *
                   s.guess.q_C_I)
                      .normalized();
  s.guess.p_C_I += Eigen::Vector3d(0.01, -0.01, 0.005);
  EXPECT_TRUE(InterpolateGroundTruth(s.run.dataset.groundtruth,
                                     s.run.dataset.frames.front().t_ns, &s.gt0));
  return s;
}

// What the node published, as a subscriber on the same memq:// instance sees it.
struct Published {
  std::vector<estimate_t> estimates;
  int64_t imu_rate = 0, imu_rate_valid = 0;
  std::vector<status_t> status;
  void OnEstimate(const lcm::ReceiveBuffer* b, const std::string&) {
    estimate_t m;
    EXPECT_EQ(DecodeEstimate(b->data, static_cast<int>(b->data_size), &m), DecodeError::kNone);
    estimates.push_back(m);
  }
  void OnImuRate(const lcm::ReceiveBuffer* b, const std::string&) {
    imu_rate_t m;
    EXPECT_EQ(DecodeImuRate(b->data, static_cast<int>(b->data_size), &m), DecodeError::kNone);
    ++imu_rate;
    imu_rate_valid += m.valid ? 1 : 0;
  }
  void OnStatus(const lcm::ReceiveBuffer* b, const std::string&) {
    status_t m;
    EXPECT_EQ(DecodeStatus(b->data, static_cast<int>(b->data_size), &m), DecodeError::kNone);
    status.push_back(m);
  }
};

// Streams the simulation through a node on memq://; every `corrupt_every`-th message (0:
// none) is damaged in turn (truncated, wrong type, bytes appended, NaN) and `*injected`
// counts each cause.
void RunNode(const NodeSetup& s, int corrupt_every, Published* pub, LcmNodeCounters* counters,
             StreamingStatus* status, std::optional<StreamOutput>* latest,
             DecodeCounters* injected, size_t* landmarks_at_end = nullptr) {
  LcmNodeOptions no;
  no.imu_lcm_queue = 100000;  // memq queues what is published before Run() handles it
  no.frame_lcm_queue = 10000;
  no.status_period_s = 0.05;
  // memq hands the node the whole stream at once, far faster than real time: the replay's
  // queue settings (no frame dropped, the filter sees the replay's order), not the live ones.
  no.streaming.frame_policy = FramePolicy::kBlock;
  no.streaming.max_imu_lead_s = 0.0;
  no.streaming.imu_queue_capacity = static_cast<int>(s.run.dataset.imu.size()) + 1;
  StreamingEstimator est(no.streaming, s.options, s.guess, s.run.truth.noise);
  if (s.options.mode == FilterMode::kMap) {
    est.SetMapLandmarks(s.run.dataset.landmarks, LandmarkFrame::kWorld);
  }
  est.SetGroundTruthInit(s.gt0);
  LcmNode node("memq://", no, &est);
  node.lcm().subscribe(no.channels.estimate, &Published::OnEstimate, pub);
  node.lcm().subscribe(no.channels.imu_rate, &Published::OnImuRate, pub);
  node.lcm().subscribe(no.channels.status, &Published::OnStatus, pub);
  const Dataset& ds = s.run.dataset;
  int64_t sent = 0;
  auto publish = [&](const std::string& channel, std::vector<uint8_t> bytes, bool nan_done) {
    ++sent;
    if (corrupt_every > 0 && sent % corrupt_every == 0) {
      switch ((sent / corrupt_every) % 4) {
        case 0: bytes.resize(bytes.size() / 2); ++injected->truncated; break;
        case 1: bytes[1] ^= 0x40; ++injected->wrong_type; break;
        case 2: bytes.push_back(7); ++injected->wrong_size; break;
        default:
          if (nan_done) {
            ++injected->non_finite;
          } else {
            bytes.resize(bytes.size() - 1);
            ++injected->truncated;
          }
      }
    }
    node.lcm().publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
  };
  auto on_ready = [&] {
    size_t i = 0, j = 0;
    while (i < ds.imu.size() || j < ds.frames.size()) {
      const bool nan = corrupt_every > 0 && (sent + 1) % corrupt_every == 0 &&
                       ((sent + 1) / corrupt_every) % 4 == 3;
      if (j >= ds.frames.size() || (i < ds.imu.size() && ds.imu[i].t_ns <= ds.frames[j].t_ns)) {
        imu_sample_t m = ImuMessage(ds.imu[i++]);
        if (nan) m.w_I_rad_s[1] = std::nan("");
        publish(no.channels.imu, Encode(m), nan);
      } else {
        features_t m = FeaturesMessage(ds.frames[j].t_ns, ds.frames[j].features);
        ++j;
        const bool can = nan && !m.u_px.empty();
        if (can) m.u_px.back() = std::nan("");
        publish(no.channels.features, Encode(m), can);
      }
    }
  };
  const int64_t total = static_cast<int64_t>(ds.imu.size() + ds.frames.size());
  node.Run(
      [&] {
        const LcmNodeCounters& c = node.counters();
        return c.imu_received + c.features_received >= total;
      },
      on_ready);
  *counters = node.counters();
  *status = est.Status();
  *latest = est.Latest();
  if (landmarks_at_end) *landmarks_at_end = est.Landmarks().size();
}

// Every message in, one estimate out per frame, and the replay's td at the end.
void ExpectStreamInEstimatesOutAsTheReplay(const NodeSetup& s) {
  Estimator det(s.options, s.guess, s.run.truth.noise);
  if (s.options.mode == FilterMode::kMap) {
    det.SetMapLandmarks(s.run.dataset.landmarks, LandmarkFrame::kWorld);
  }
  det.SetGroundTruthInit(s.gt0);
  const ReplayResult replay = RunReplay(s.run.dataset, &det);
  ASSERT_FALSE(replay.records.empty());
  const double td_replay = replay.records.back().estimate.td_s;

  Published pub;
  LcmNodeCounters c;
  StreamingStatus st;
  std::optional<StreamOutput> latest;
  DecodeCounters injected;
  size_t landmarks = 0;
  RunNode(s, 0, &pub, &c, &st, &latest, &injected, &landmarks);
  const Dataset& ds = s.run.dataset;
  EXPECT_EQ(landmarks, replay.landmarks.size());
  if (s.options.mode == FilterMode::kSlam) EXPECT_GT(landmarks, 0u);
  EXPECT_EQ(c.imu_received, static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(c.features_received, static_cast<int64_t>(ds.frames.size()));
  EXPECT_EQ(c.decode.total(), 0);
  EXPECT_EQ(st.imu_accepted, static_cast<int64_t>(ds.imu.size()));
  EXPECT_EQ(st.frames_accepted, static_cast<int64_t>(ds.frames.size()));
  EXPECT_EQ(st.frames_dropped_queue_full, 0);
  // One estimate message per camera-rate output, one IMU-rate message per accepted sample.
  EXPECT_EQ(static_cast<int64_t>(pub.estimates.size()), st.outputs);
  EXPECT_EQ(c.estimates_published, st.outputs);
  EXPECT_EQ(pub.imu_rate, st.imu_accepted);
  // Valid once the filter has an estimate, within imu_rate_horizon_s of it (the whole stream
  // arrives at once here, so the IMU runs ahead of the filter by more than that at times).
  EXPECT_GT(pub.imu_rate_valid, 0);
  EXPECT_EQ(pub.imu_rate_valid, c.imu_rate_valid);
  EXPECT_EQ(c.publish_failures, 0);
  EXPECT_TRUE(c.flushed);
  ASSERT_FALSE(pub.status.empty());
  EXPECT_EQ(pub.status.back().imu_received, c.imu_received);
  // The last estimate published is the estimator's, and its td the replay's.
  ASSERT_TRUE(latest.has_value());
  const estimate_t* last = nullptr;
  for (const estimate_t& e : pub.estimates) {
    if (e.has_estimate) last = &e;
  }
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->t_cam_ns, latest->frame.t_cam_ns);
  EXPECT_EQ(last->td_s, latest->estimate.td_s);
  EXPECT_NEAR(last->td_s, td_replay, 1e-4);
  EXPECT_NEAR(last->td_s, s.run.truth.calib.td_s, 3e-3);
}

TEST(LcmNode, SimulatedStreamInEstimatesOutAsTheReplay) {
  ExpectStreamInEstimatesOutAsTheReplay(MakeSetup());
}

// The SLAM mode (the hybrid, landmarks in the state) through the node as through the replay.
TEST(LcmNode, SlamModeStreamInEstimatesOutAsTheReplay) {
  ExpectStreamInEstimatesOutAsTheReplay(MakeSetup(FilterMode::kSlam));
}

TEST(LcmNode, CorruptMessagesAreCountedByCauseAndSkipped) {
  const NodeSetup s = MakeSetup();
  Published pub;
  LcmNodeCounters c;
  StreamingStatus st;
  std::optional<StreamOutput> latest;
  DecodeCounters injected;
  RunNode(s, 100, &pub, &c, &st, &latest, &injected);  // 1 %
  EXPECT_GT(injected.total(), 5);
  EXPECT_GT(injected.non_finite, 0);
  EXPECT_EQ(c.decode.truncated, injected.truncated);
  EXPECT_EQ(c.decode.wrong_type, injected.wrong_type);
  EXPECT_EQ(c.decode.wrong_size, injected.wrong_size);
  EXPECT_EQ(c.decode.non_finite, injected.non_finite);
  ASSERT_FALSE(pub.status.empty());
  const status_t& last_status = pub.status.back();
  EXPECT_EQ(last_status.decode_truncated + last_status.decode_wrong_type +
                last_status.decode_wrong_size + last_status.decode_non_finite,
            injected.total());
  const Dataset& ds = s.run.dataset;
  EXPECT_EQ(st.imu_accepted + st.frames_accepted + c.decode.total(),
            static_cast<int64_t>(ds.imu.size() + ds.frames.size()));
  // Still converges.
  ASSERT_TRUE(latest.has_value());
  EXPECT_NEAR(latest->estimate.td_s, s.run.truth.calib.td_s, 3e-3);
}

}  // namespace
}  // namespace tdvio

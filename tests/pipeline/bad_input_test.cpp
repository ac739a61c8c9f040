// End-to-end bad-input tests of the replay path (RunReplay -> Estimator, map mode) with the
// simulator as the oracle: lm-map (Li & Mourikis sec. 7.2.1: known map points, td = 30 ms)
// shortened to 20 s, replayed once clean and once per kind of damage. Each test checks that
// the damage is counted or reported where it happened, that no estimate (nor the
// covariance) becomes non-finite, that the filter carries on, and that the estimates after
// the damage still agree with the truth (DESIGN.md, "Errors").
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/time.h"
#include "tdvio/filter/estimator.h"
#include "pipeline/replay.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"
#include "state/state.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

constexpr double kDurationS = 20.0;
constexpr uint64_t kSeed = 11;

sim::SimulatedRun MakeRun() {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-map");
  cfg.duration_s = kDurationS;
  return sim::Simulate(cfg, kSeed);
}

/// The initial guess: td 10 ms off, extrinsics 1 deg and 1 cm off (inside the priors).
CameraImuCalibration Guess(const CameraImuCalibration& truth) {
  CameraImuCalibration g = truth;
  g.td_s = truth.td_s - 0.010;
  g.q_C_I = (Eigen::Quaterniond(Eigen::AngleAxisd(
                 1.0 * kPi / 180.0, Eigen::Vector3d(1, -1, 0.5).normalized())) *
             truth.q_C_I)
                .normalized();
  g.p_C_I = truth.p_C_I + Eigen::Vector3d(0.01, -0.01, 0.005);
  return g;
}

struct Replayed {
  std::unique_ptr<Estimator> estimator;
  ReplayResult result;
};

/// Replays `dataset` (map mode, world landmarks, ground-truth init at the first frame) with
/// the options of the simulated sensors.
Replayed Replay(const Dataset& dataset, const sim::SimTruth& truth) {
  EstimatorOptions o;
  o.mode = FilterMode::kMap;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = truth.pixel_noise_px;
  o.propagation.gravity_mps2 = truth.gravity_mps2;
  Replayed r;
  r.estimator = std::make_unique<Estimator>(o, Guess(truth.calib), truth.noise);
  r.estimator->SetMapLandmarks(dataset.landmarks, LandmarkFrame::kWorld);
  GroundTruthSample g0;
  EXPECT_TRUE(InterpolateGroundTruth(dataset.groundtruth, dataset.frames.front().t_ns, &g0));
  r.estimator->SetGroundTruthInit(g0);
  r.result = RunReplay(dataset, r.estimator.get());
  return r;
}

bool Finite(const EstimateSnapshot& e) {
  return e.q_G_I.coeffs().allFinite() && e.p_G_I.allFinite() && e.v_G_I.allFinite() &&
         e.bg_rad_s.allFinite() && e.ba_mps2.allFinite() && e.q_C_I.coeffs().allFinite() &&
         e.p_C_I.allFinite() && std::isfinite(e.td_s) && e.sigma_theta_G_rad().allFinite() &&
         e.sigma_p_G_I_m().allFinite() && e.sigma_v_G_I_mps().allFinite() &&
         e.sigma_phi_C_rad().allFinite() && e.sigma_p_C_I_m().allFinite() &&
         std::isfinite(e.sigma_td_s());
}

/// Every recorded estimate and the final covariance are finite.
void ExpectAllFinite(const Replayed& r) {
  int64_t bad = 0;
  for (const ReplayRecord& rec : r.result.records) bad += Finite(rec.estimate) ? 0 : 1;
  EXPECT_EQ(bad, 0) << "non-finite estimates among " << r.result.records.size() << " records";
  ASSERT_TRUE(r.estimator->initialized());
  EXPECT_TRUE(Finite(r.estimator->estimate()));
  EXPECT_TRUE(r.estimator->estimate().covariance_finite);
}

/// Largest position error of the records with IMU time in [from_ns, to_ns].
double MaxPositionError(const Replayed& r, const std::vector<GroundTruthSample>& gt,
                        int64_t from_ns, int64_t to_ns = std::numeric_limits<int64_t>::max()) {
  double worst = 0.0;
  for (const ReplayRecord& rec : r.result.records) {
    if (rec.estimate.t_ns < from_ns || rec.estimate.t_ns > to_ns) continue;
    GroundTruthSample g;
    if (!InterpolateGroundTruth(gt, rec.estimate.t_ns, &g)) continue;
    worst = std::max(worst, (rec.estimate.p_G_I - g.p_G_I).norm());
  }
  return worst;
}

/// Final td error in sigmas of the filter.
double TdErrorInSigmas(const Replayed& r, const sim::SimTruth& truth) {
  const EstimateSnapshot e = r.estimator->estimate();
  return std::abs(e.td_s - truth.calib.td_s) / e.sigma_td_s();
}

int64_t CountStatus(const ReplayResult& r, FrameStatus s, int64_t after_t_cam_ns = 0) {
  return std::count_if(r.frames.begin(), r.frames.end(), [&](const FrameResult& f) {
    return f.status == s && f.t_cam_ns > after_t_cam_ns;
  });
}

// The clean run is the reference of the others: it must itself be right.
TEST(BadInput, CleanRunIsTheReference) {
  const sim::SimulatedRun run = MakeRun();
  const Replayed r = Replay(run.dataset, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  const EstimatorCounters& c = r.result.counters;
  EXPECT_EQ(c.imu_gaps, 0);
  EXPECT_EQ(c.imu_rejected_out_of_order + c.imu_rejected_non_finite, 0);
  EXPECT_EQ(c.frames_dropped, 0);
  EXPECT_EQ(c.observations.non_finite, 0);
  // Every frame updates, alone or (the first window's) held for the first update.
  EXPECT_GE(c.frames_used + c.frames_held, static_cast<int64_t>(run.dataset.frames.size()) - 2);
  // 2-dof gate at 0.99: about 1% of the clean observations fall outside.
  EXPECT_LT(c.observations.gated, 0.03 * c.observations.used);
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  EXPECT_LT(MaxPositionError(r, run.dataset.groundtruth, 0), 0.2);
  std::cerr << "clean: td " << r.estimator->estimate().td_s * 1e3 << " ms (truth "
            << run.truth.calib.td_s * 1e3 << ", sigma " << r.estimator->estimate().sigma_td_s() * 1e3
            << "), max |dp| " << MaxPositionError(r, run.dataset.groundtruth, 0) << " m, gated "
            << c.observations.gated << " of " << c.observations.used + c.observations.gated
            << "\n";
  for (const ReplayRecord& rec : r.result.records) {
    if (rec.t_cam_ns < run.dataset.frames[20].t_ns) continue;
    std::cerr << "clean at frame 20: extrinsic rotation sigma "
              << rec.estimate.sigma_phi_C_rad().transpose() * 180.0 / kPi << " deg, td sigma "
              << rec.estimate.sigma_td_s() * 1e3 << " ms\n";
    break;
  }
}

// 0.3 s of IMU samples removed at t = 10 s: counted once as a gap, the frames over it are
// propagated across the gap (with its process noise) and say so; the filter carries on.
TEST(BadInput, ImuGapIsCountedAndTheFilterContinues) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  const int64_t gap_from = run.truth.t0_ns + SecondsToNs(10.0);
  const int64_t gap_to = run.truth.t0_ns + SecondsToNs(10.3);
  const size_t n0 = ds.imu.size();
  ds.imu.erase(std::remove_if(ds.imu.begin(), ds.imu.end(),
                              [&](const ImuSample& s) { return s.t_ns > gap_from && s.t_ns < gap_to; }),
               ds.imu.end());
  ASSERT_EQ(n0 - ds.imu.size(), 29u);  // 100 Hz: samples at 10.01 .. 10.29 s

  const Replayed r = Replay(ds, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  const EstimatorCounters& c = r.result.counters;
  EXPECT_EQ(c.imu_gaps, 1);
  EXPECT_EQ(c.imu_accepted, static_cast<int64_t>(ds.imu.size()));
  // The frames processed across the gap (three: 10 Hz camera, 0.3 s gap) say so in their
  // message (the propagator's); they are still updated.
  int64_t gap_messages = 0;
  for (const FrameResult& f : r.result.frames) {
    if (f.message.find("IMU gap") == std::string::npos) continue;
    ++gap_messages;
    EXPECT_GT(f.t_imu_ns, gap_from) << f.message;
    EXPECT_LT(f.t_imu_ns, gap_to + SecondsToNs(0.1)) << f.message;
    EXPECT_EQ(f.status, FrameStatus::kUpdated) << f.message;
  }
  EXPECT_EQ(gap_messages, 3);
  // The filter continues: every frame after the gap is updated.
  const int64_t after = gap_to + SecondsToNs(0.1);
  int64_t frames_after = 0;
  for (const CameraFrame& f : ds.frames) frames_after += f.t_ns > after ? 1 : 0;
  EXPECT_GE(frames_after, 90);
  EXPECT_EQ(CountStatus(r.result, FrameStatus::kUpdated, after), frames_after);
  // Sane after it: position within 0.2 m from 1 s after the gap, td within 3 sigma.
  const double dp_after = MaxPositionError(r, run.dataset.groundtruth, gap_to + SecondsToNs(1.0));
  EXPECT_LT(dp_after, 0.2);
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  std::cerr << "gap: max |dp| over the gap "
            << MaxPositionError(r, run.dataset.groundtruth, gap_from, gap_to + SecondsToNs(1.0))
            << " m, after " << dp_after << " m\n";
}

// Two IMU samples swapped and one duplicated: the late one and the duplicate are rejected
// as out of order (counted), the rest goes on as if nothing happened.
TEST(BadInput, ImuOutOfOrderAndDuplicateAreRejectedWithCounts) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  const size_t n0 = ds.imu.size();
  std::swap(ds.imu[800], ds.imu[801]);       // 801 arrives first; 800 is then behind it
  ds.imu.insert(ds.imu.begin() + 1200, ds.imu[1200]);  // the same sample twice

  const Replayed r = Replay(ds, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  const EstimatorCounters& c = r.result.counters;
  EXPECT_EQ(c.imu_rejected_out_of_order, 2);
  EXPECT_EQ(c.imu_rejected_non_finite, 0);
  EXPECT_EQ(c.imu_accepted, static_cast<int64_t>(n0) - 1);
  EXPECT_EQ(c.imu_gaps, 0);  // one missing sample: a 20 ms step, below max_imu_gap_s
  EXPECT_EQ(c.frames_dropped, 0);
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  EXPECT_LT(MaxPositionError(r, run.dataset.groundtruth, 0), 0.2);
}

// An IMU sample with a NaN gyro and one with an inf accelerometer (stamps between two good
// samples): rejected as non-finite, counted, never integrated.
TEST(BadInput, NonFiniteImuSamplesAreRejected) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  ImuSample nan = ds.imu[700], inf = ds.imu[1300];
  nan.t_ns += 1000;
  nan.w_I_rad_s.y() = std::numeric_limits<double>::quiet_NaN();
  inf.t_ns += 1000;
  inf.a_I_mps2.z() = std::numeric_limits<double>::infinity();
  ds.imu.insert(ds.imu.begin() + 1301, inf);
  ds.imu.insert(ds.imu.begin() + 701, nan);

  const Replayed r = Replay(ds, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  const EstimatorCounters& c = r.result.counters;
  EXPECT_EQ(c.imu_rejected_non_finite, 2);
  EXPECT_EQ(c.imu_rejected_out_of_order, 0);
  EXPECT_EQ(c.imu_accepted, static_cast<int64_t>(run.dataset.imu.size()));
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  EXPECT_LT(MaxPositionError(r, run.dataset.groundtruth, 0), 0.2);
}

// A NaN and an inf pixel: each counted as non_finite on its own frame, which is still
// updated with the other observations.
TEST(BadInput, NonFiniteObservationsAreCounted) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  ASSERT_GE(ds.frames[50].features.size(), 2u);
  ASSERT_GE(ds.frames[80].features.size(), 2u);
  ds.frames[50].features[0].uv_px.x() = std::numeric_limits<double>::quiet_NaN();
  ds.frames[80].features[1].uv_px.y() = -std::numeric_limits<double>::infinity();

  const Replayed r = Replay(ds, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  EXPECT_EQ(r.result.counters.observations.non_finite, 2);
  for (const int k : {50, 80}) {
    const auto it = std::find_if(r.result.frames.begin(), r.result.frames.end(),
                                 [&](const FrameResult& f) { return f.t_cam_ns == ds.frames[k].t_ns; });
    ASSERT_NE(it, r.result.frames.end()) << "frame " << k;
    EXPECT_EQ(it->observations.non_finite, 1) << "frame " << k;
    EXPECT_EQ(it->status, FrameStatus::kUpdated) << "frame " << k;
  }
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  EXPECT_LT(MaxPositionError(r, run.dataset.groundtruth, 0), 0.2);
}

// A frame stamped before the previous one (and one stamped the same): dropped, counted,
// with a message; the frames after it are processed as usual.
TEST(BadInput, FrameStampedBeforeThePreviousIsDroppedWithAMessage) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  ds.frames[100].t_ns = ds.frames[99].t_ns - SecondsToNs(0.001);
  ds.frames[150].t_ns = ds.frames[149].t_ns;

  const Replayed r = Replay(ds, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  EXPECT_EQ(r.result.counters.frames_dropped, 2);
  EXPECT_EQ(r.result.counters.frames_received, static_cast<int64_t>(ds.frames.size()));
  std::vector<FrameResult> dropped;
  for (const FrameResult& f : r.result.frames) {
    if (f.status == FrameStatus::kDropped) dropped.push_back(f);
  }
  ASSERT_EQ(dropped.size(), 2u);
  EXPECT_EQ(dropped[0].t_cam_ns, ds.frames[100].t_ns);
  EXPECT_EQ(dropped[1].t_cam_ns, ds.frames[150].t_ns);
  for (const FrameResult& f : dropped) {
    EXPECT_NE(f.message.find("not after the previous"), std::string::npos) << f.message;
    EXPECT_NE(f.message.find(std::to_string(f.t_cam_ns)), std::string::npos) << f.message;
  }
  // The next frames are processed; every frame gets exactly one result.
  EXPECT_EQ(r.result.frames.size(), ds.frames.size());
  // (frames 101.. except 150; frame 100's stamp is now before frame 99's)
  EXPECT_EQ(CountStatus(r.result, FrameStatus::kUpdated, ds.frames[99].t_ns),
            static_cast<int64_t>(ds.frames.size()) - 101 - 1);
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  EXPECT_LT(MaxPositionError(r, run.dataset.groundtruth, 0), 0.2);
}

/// Moves `fraction` of the observations of frames [first_frame, end) by 50 px in a random
/// direction (fixed seed), one of them in first_frame itself when `hit_first_frame`.
/// Returns the number moved and their total; *frames_hit gets the indices of the frames
/// with an outlier.
struct Outliers {
  int64_t moved = 0, total = 0;
  std::vector<size_t> frames_hit;
};
Outliers AddOutliers(Dataset* ds, size_t first_frame, double fraction,
                     bool hit_first_frame = false) {
  std::vector<std::pair<size_t, FeatureObservation*>> all;
  for (size_t k = first_frame; k < ds->frames.size(); ++k) {
    for (FeatureObservation& o : ds->frames[k].features) all.emplace_back(k, &o);
  }
  sim::SimRng rng = testing::TestRng(2024);
  testing::Shuffle(&all, &rng);
  Outliers out;
  out.total = static_cast<int64_t>(all.size());
  out.moved = static_cast<int64_t>(std::llround(fraction * static_cast<double>(all.size())));
  if (hit_first_frame && out.moved > 0) {
    // Unless the draw already put one there, swap the first shuffled observation of
    // first_frame into the moved part (a frame of n observations is hit by a 5% draw only
    // with probability 1 - 0.95^n).
    auto in_first = [&](const auto& e) { return e.first == first_frame; };
    if (std::none_of(all.begin(), all.begin() + out.moved, in_first)) {
      const auto it = std::find_if(all.begin(), all.end(), in_first);
      if (it != all.end()) std::iter_swap(all.begin(), it);
    }
  }
  for (int64_t i = 0; i < out.moved; ++i) {
    const double a = rng.Uniform(0.0, 2.0 * kPi);
    all[i].second->uv_px += 50.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
    out.frames_hit.push_back(all[i].first);
  }
  std::sort(out.frames_hit.begin(), out.frames_hit.end());
  return out;
}

void ExpectOutliersRejected(const sim::SimulatedRun& run, const Dataset& ds, const Outliers& o) {
  const Replayed r = Replay(ds, run.truth);
  ASSERT_FALSE(r.result.stopped) << r.result.stop_reason;
  ExpectAllFinite(r);
  const ObservationCounts& c = r.result.counters.observations;
  // All outliers rejected (by the frame's RANSAC-PnP check, or the gate), plus ~1% of the
  // inliers (the gate's false alarms at 0.99).
  const int64_t rejected = c.gated + c.pnp_outlier;
  EXPECT_GE(rejected, static_cast<int64_t>(0.95 * static_cast<double>(o.moved)));
  EXPECT_LE(rejected, o.moved + o.total / 33);
  EXPECT_LT(TdErrorInSigmas(r, run.truth), 3.0);
  EXPECT_LT(MaxPositionError(r, run.dataset.groundtruth, 0), 0.2);
  std::cerr << "outliers: " << o.moved << " of " << o.total << " moved by 50 px (first in frame "
            << o.frames_hit.front() << "), PnP outliers " << c.pnp_outlier << ", gated "
            << c.gated << ", used " << c.used
            << ", frames without update " << r.result.counters.frames_no_update << ", td err "
            << (r.estimator->estimate().td_s - run.truth.calib.td_s) * 1e3 << " ms ("
            << TdErrorInSigmas(r, run.truth) << " sigma), max |dp| "
            << MaxPositionError(r, run.dataset.groundtruth, 0) << " m\n";
}

// 5% of the observations from frame 20 (2 s) on (the filter has converged: extrinsic
// rotation sigma <= 0.5 deg, td sigma 2.5 ms in the clean run, so a 50 px miss is far
// outside the gate) moved by 50 px in a random direction: rejected by the chi-square gate, td stays within 3 sigma of the truth.
TEST(BadInput, GrossOutliersAfterConvergenceAreGated) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  const Outliers o = AddOutliers(&ds, 20, 0.05);
  ASSERT_GT(o.moved, 40);
  ExpectOutliersRejected(run, ds, o);
}

// The same from the first update on. With the default priors (extrinsic rotation 5 deg, td
// 30 ms) the predicted pixel sigma of the first update is ~40 px, so the per-observation
// 2-dof gate (3.03 sigma) alone lets a 50 px outlier in frame 1 through; before the RANSAC-PnP
// check (update/pnp_consistency.h) that update moved the position by ~0.7 m while its sigma
// said 5 cm, every later observation was gated (1119 of 1140) and the filter dead-reckoned:
// 317 m position error after 20 s, td 6.5 sigma off. The frame's own geometry rejects them.
TEST(BadInput, GrossOutliersFromTheFirstUpdateAreRejected) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  // Frame 1 holds 6 of the 1140 observations: a plain 5% draw hits it with probability
  // ~0.26 (the std::shuffle draw of the former version did), so it is hit on purpose.
  const Outliers o = AddOutliers(&ds, 1, 0.05, /*hit_first_frame=*/true);
  ASSERT_EQ(o.frames_hit.front(), 1u);  // the case that breaks the filter
  ExpectOutliersRejected(run, ds, o);
}

// The accelerometer in g instead of m/s^2 for the whole run (every a_I divided by 9.81):
// the propagation then misses ~8.8 m/s^2 of specific force, a bias ~90 sigma outside its
// prior. It must not crash or produce NaN, and it must report the problem (a loss declared
// by the health monitor, or most observations gated / frames without update). What happens
// (seed 11, measured, session 6): the first ~9 frames are updated with ever fewer
// observations, then most are gated; the monitor declares "diverging" (112 of 132
// observations gated over 2 s), re-initialises, and does so 7 times in the 20 s (649 of 894
// observations gated). Before session 6 an update at ~9 s made the covariance indefinite and
// the filter stopped; such an update is now rejected instead. Neither says that the IMU is
// the cause; a gravity check of the accelerometer at init would.
TEST(BadInput, AccelerometerInGIsReported) {
  const sim::SimulatedRun run = MakeRun();
  Dataset ds = run.dataset;
  for (ImuSample& s : ds.imu) s.a_I_mps2 /= 9.81;

  Replayed r;
  ASSERT_NO_THROW(r = Replay(ds, run.truth));
  // The health monitor declares it lost (most observations gated) and re-initialises; the
  // run may end lost, so only the recorded estimates are checked for finiteness.
  int64_t bad = 0;
  for (const ReplayRecord& rec : r.result.records) bad += Finite(rec.estimate) ? 0 : 1;
  EXPECT_EQ(bad, 0);
  const EstimatorCounters& c = r.result.counters;
  const int64_t n_obs = c.observations.used + c.observations.rejected();
  const double gated_fraction =
      n_obs > 0 ? static_cast<double>(c.observations.gated) / static_cast<double>(n_obs) : 0.0;
  const bool reported = r.result.stopped || r.estimator->health().losses > 0 ||
                        gated_fraction > 0.2 ||
                        c.frames_no_update > static_cast<int64_t>(ds.frames.size()) / 5;
  EXPECT_TRUE(reported) << "gated " << c.observations.gated << " of " << n_obs
                        << ", frames without update " << c.frames_no_update;
  if (r.result.stopped) {
    EXPECT_FALSE(r.result.stop_reason.empty());
  }
  // Nothing processed before a stop is lost: one result per frame fed.
  EXPECT_EQ(static_cast<int64_t>(r.result.frames.size()), c.frames_received);
  EXPECT_FALSE(r.result.stopped) << "an update that would break P is rejected, not a stop: "
                                 << r.result.stop_reason;
  std::cerr << "accel in g: " << (r.result.stopped ? "stopped: " + r.result.stop_reason : "ran")
            << ", losses " << r.estimator->health().losses << " (" << r.estimator->health().reason
            << ")"
            << ", frames " << c.frames_used << " used / " << c.frames_no_update
            << " without update / " << c.frames_dropped << " dropped of "
            << ds.frames.size() << ", gated " << c.observations.gated << " of " << n_obs
            << ", final ba " << r.estimator->estimate().ba_mps2.transpose() << ", max |dp| "
            << MaxPositionError(r, run.dataset.groundtruth, 0) << " m\n";
}

}  // namespace
}  // namespace tdvio

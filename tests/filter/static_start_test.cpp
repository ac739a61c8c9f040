// Static start of the MSCKF on real data (issue #5 item 2): EuRoC V1_01 tracks, the MAV at
// rest with spinning rotors for ~5 s, then take-off; T_cam_imu 1 deg / 2 cm off. With
// config/msckf_euroc.yaml the filter waits for the take-off (init.wait_for_motion) and
// starts from the rest before it. Oracle: hardware-synchronised data (td ~ 0), so a shift
// added to every camera stamp must move td by minus the shift; ground-truth poses for ATE.
// Needs the shared data (test_support/shared_data.h).
#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "tdvio/core/time.h"
#include "tdvio/eval/trajectory_error.h"
#include "tdvio/filter/estimator.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "pipeline/replay.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

struct StartRun {
  double td_s = 0, sigma_td_s = 0, ate_m = 0;
  double init_after_s = 0;  ///< IMU time of the first state after the first IMU sample
  int64_t tracks_gated = 0;
  std::string diagnosis;
};

class EurocStaticStart : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::SharedDataPath("euroc_v1_01_tracks");
    if (dir_.empty()) return;  // skipped, or failed under TDVIO_REQUIRE_DATA (shared_data.h)
    data_ = ReadDataset(dir_);
    options_ = LoadEstimatorOptions(std::string(TDVIO_SOURCE_DIR) + "/config/msckf_euroc.yaml");
    bool has_T = false;
    calib_ = LoadKalibrCamchain(
        std::string(TDVIO_SOURCE_DIR) + "/config/camchains/euroc_v1_01_1deg_2cm.yaml", "cam0", &has_T);
    ASSERT_TRUE(has_T);
    noise_ = LoadKalibrImu(dir_ + "/imu.yaml");
  }

  StartRun Run(double shift_s) const {
    Dataset ds = data_;
    ShiftCameraStamps(&ds, shift_s);
    Estimator est(options_, calib_, noise_);
    const ReplayResult r = RunReplay(ds, &est);
    StartRun out;
    out.diagnosis = DiagnoseRun(r);
    if (r.records.empty()) return out;
    out.td_s = r.records.back().estimate.td_s;
    out.sigma_td_s = r.records.back().estimate.sigma_td_s();
    out.init_after_s = NsToSeconds(r.records.front().estimate.t_ns - ds.imu.front().t_ns);
    out.tracks_gated = r.counters.msckf.gated;
    Trajectory e, g;
    for (const ReplayRecord& rec : r.records) {
      e.push_back({rec.estimate.t_ns, rec.estimate.p_G_I, rec.estimate.q_G_I});
    }
    for (const GroundTruthSample& s : ds.groundtruth) g.push_back({s.t_ns, s.p_G_I, s.q_G_I});
    eval::TrajectoryErrorOptions eo;
    eo.alignment = eval::AlignmentType::kSe3;
    out.ate_m = eval::ComputeAte(e, g, eo).trans_rmse_m;
    return out;
  }

  std::string dir_;
  Dataset data_;
  EstimatorOptions options_;
  CameraImuCalibration calib_;
  ImuNoise noise_;
};

TEST_F(EurocStaticStart, WaitsForTakeOffAndShiftsMoveTdByMinusTheShift) {
  ASSERT_TRUE(options_.init.wait_for_motion);
  const StartRun r0 = Run(0.0);
  std::printf("shift 0: td %.3f +- %.3f ms, ATE %.4f m, %lld tracks gated, start %.2f s\n",
              r0.td_s * 1e3, r0.sigma_td_s * 1e3, r0.ate_m,
              static_cast<long long>(r0.tracks_gated), r0.init_after_s);
  EXPECT_TRUE(r0.diagnosis.empty()) << r0.diagnosis;
  EXPECT_NEAR(r0.td_s, 0.0, 1e-3);  // hardware-synchronised
  EXPECT_LE(r0.ate_m, 0.085);  // 0.073 m at 11 clones, 0.077 m at 15 (session 5)
  // The MAV takes off ~5.0 s after the first IMU sample (ground truth); the filter starts
  // there, not at the end of the first 3 s rest window.
  EXPECT_GT(r0.init_after_s, 4.9);
  EXPECT_LT(r0.init_after_s, 5.4);
  for (const double shift_ms : {20.0, -20.0, 10.0}) {
    const StartRun r = Run(shift_ms * 1e-3);
    const double moved_ms = (r.td_s - r0.td_s) * 1e3;
    std::printf("shift %+.0f ms: td %.3f +- %.3f ms, moved %.3f ms, ATE %.4f m, %lld tracks gated\n",
                shift_ms, r.td_s * 1e3, r.sigma_td_s * 1e3, moved_ms, r.ate_m,
                static_cast<long long>(r.tracks_gated));
    EXPECT_TRUE(r.diagnosis.empty()) << "shift " << shift_ms << " ms: " << r.diagnosis;
    EXPECT_NEAR(moved_ms, -shift_ms, 0.3) << "shift " << shift_ms << " ms";
    EXPECT_LT(r.ate_m, 0.15) << "shift " << shift_ms << " ms";
  }
}

// The old start (as soon as 3 s of rest are covered, ~2 s before take-off): the velocity
// sigma grows unchecked at rest, and the first moving updates are linearised far off. With
// plain first-estimate (FEJ) updates the +20 ms case loses track there (the evidence for
// the wait); the iterated updates (msckf.iterated_updates) re-linearise those first large
// corrections and survive it (td -20.06 ms measured), and so do plain updates with the
// observability-constrained Jacobians at the current estimates (msckf.jacobians: oc, the
// default; td -19.67 ms measured).
TEST_F(EurocStaticStart, EarlyStartNeedsTheWaitOrIteratedOrOcUpdates) {
  struct Case {
    MsckfJacobians jacobians;
    bool iterated, survives;
  };
  // Session 5: plain FEJ updates survive it as well (td -19.69 ms). The FEJ warm-up is now
  // the first update that applies, not every update until the window is first full; at rest
  // the deferred first update finds no usable track, so the warm-up lasts until motion.
  for (const Case& c : {Case{MsckfJacobians::kFej, false, true}, Case{MsckfJacobians::kFej, true, true},
                        Case{MsckfJacobians::kOc, false, true}}) {
    EstimatorOptions early = options_;
    early.init.wait_for_motion = false;
    early.init.max_static_accel_std_mps2 = 0.5;  // the old config value
    early.msckf.updater.jacobians = c.jacobians;
    // Measured at the 11-clone window of the time (at 15, the default since session 5, plain
    // FEJ updates end at td -20.15 ms).
    early.msckf.max_clones = 11;
    if (!c.iterated) early.msckf.iterated_updates = 0;
    Dataset ds = data_;
    ShiftCameraStamps(&ds, 0.020);
    Estimator est(early, calib_, noise_);
    const ReplayResult r = RunReplay(ds, &est);
    ASSERT_FALSE(r.records.empty());
    const double start_s = NsToSeconds(r.records.front().estimate.t_ns - ds.imu.front().t_ns);
    const double td_ms = r.records.back().estimate.td_s * 1e3;
    std::printf("early start at %.2f s, %s %s updates: td %.3f ms, diagnosis: %s\n", start_s,
                MsckfJacobiansName(c.jacobians), c.iterated ? "iterated" : "plain", td_ms,
                DiagnoseRun(r).c_str());
    EXPECT_LT(start_s, 3.5);
    if (c.survives) {
      EXPECT_TRUE(DiagnoseRun(r).empty()) << MsckfJacobiansName(c.jacobians);
      EXPECT_NEAR(td_ms, -20.0, 0.5) << MsckfJacobiansName(c.jacobians);
    } else {
      EXPECT_FALSE(DiagnoseRun(r).empty());
    }
  }
}

}  // namespace
}  // namespace tdvio

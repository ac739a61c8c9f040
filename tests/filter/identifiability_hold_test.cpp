// identifiability.hold_td_when_degenerate on a simulated run whose whole motion is
// degenerate for td (constant velocity, constant yaw rate: constant rate and specific force,
// Li & Mourikis Lemma 6.2), with an error the model lacks (the camera's focal length 1% off).
// td starts at the truth with a 1 ms prior; the unmodelled error then drags it along the
// direction the motion does not observe unless it is held. Measured both ways (printed; the
// figures are in docs/RESULTS.md, "Identifiability monitor").
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"
#include "tdvio/filter/estimator.h"
#include "pipeline/replay.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

struct Outcome {
  double td_error_ms;
  double td_sigma_ms;
  bool degenerate_at_end;
};

Outcome RunDegenerate(bool hold, uint64_t seed) {
  sim::SimulationConfig cfg = sim::ScenarioConfig("lm-map");
  cfg.duration_s = 40.0;
  sim::TrajectoryConfig& t = cfg.trajectory;
  for (sim::MotionAxis& a : t.position_m) a = sim::MotionAxis{};
  t.position_m[0].rate = 1.0;  // 1 m/s along x
  t.position_m[2].offset = 2.0;
  t.yaw_rad = sim::MotionAxis{};
  t.yaw_rad.rate = 0.3;  // rad/s about gravity
  t.pitch_rad = sim::MotionAxis{};
  t.roll_rad = sim::MotionAxis{};
  t.yaw_follows_velocity = false;
  cfg.time_offset.td0_s = 0.020;
  const sim::SimulatedRun run = sim::Simulate(cfg, seed);

  EstimatorOptions o;
  o.mode = FilterMode::kMap;
  o.init.mode = InitMode::kGroundTruth;
  o.update.pixel_sigma_px = run.truth.pixel_noise_px;
  o.propagation.gravity_mps2 = run.truth.gravity_mps2;
  o.prior.td_sigma_s = 0.001;
  o.update.first_window_s = 0.0;
  o.identifiability.hold_td_when_degenerate = hold;
  CameraImuCalibration guess = run.truth.calib;  // td at the truth
  guess.intrinsics.fu_px *= 1.01;                // the unmodelled error
  guess.intrinsics.fv_px *= 1.01;
  Estimator est(o, guess, run.truth.noise);
  est.SetMapLandmarks(run.dataset.landmarks, LandmarkFrame::kWorld);
  GroundTruthSample g0;
  EXPECT_TRUE(InterpolateGroundTruth(run.dataset.groundtruth,
                                     run.dataset.frames.front().t_ns + SecondsToNs(guess.td_s), &g0));
  est.SetGroundTruthInit(g0);
  const ReplayResult r = RunReplay(run.dataset, &est);
  EXPECT_FALSE(r.stopped) << r.stop_reason;
  const EstimateSnapshot e = est.estimate();
  return {1e3 * (e.td_s - run.truth.calib.td_s), 1e3 * e.sigma_td_s(),
          est.identifiability().status == Identifiability::kDegenerate};
}

TEST(IdentifiabilityHold, HoldingTdKeepsItWhereTheMotionCannotMoveIt) {
  double sum_off = 0, sum_on = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const Outcome off = RunDegenerate(false, seed), on = RunDegenerate(true, seed);
    std::printf("seed %llu: td error without hold %+.3f ms (sigma %.3f), with hold %+.3f ms "
                "(sigma %.3f); degenerate at the end: %d\n",
                static_cast<unsigned long long>(seed), off.td_error_ms, off.td_sigma_ms,
                on.td_error_ms, on.td_sigma_ms, on.degenerate_at_end);
    EXPECT_TRUE(on.degenerate_at_end);
    sum_off += std::abs(off.td_error_ms);
    sum_on += std::abs(on.td_error_ms);
  }
  EXPECT_LT(sum_on, sum_off);
}

}  // namespace
}  // namespace tdvio

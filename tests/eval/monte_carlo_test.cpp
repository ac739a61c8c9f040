// Monte Carlo driver (eval/monte_carlo.h): trials are deterministic in (options, index); the
// initial IMU state is drawn from the estimator's init prior around the truth when
// perturb_initial_state is on (so the NEES is a fair test from the first frame), and is the
// truth otherwise; a short lm-map run stays consistent either way; perturb_extrinsics off
// starts the extrinsics at the truth.
#include "eval/monte_carlo.h"

#include <cmath>

#include <gtest/gtest.h>

namespace tdvio {
namespace {

MonteCarloOptions ShortLmMap(bool perturb) {
  MonteCarloOptions o = MonteCarloDefaults("lm-map");
  o.sim.duration_s = 12.0;
  o.trials = 6;
  o.seed = 4;
  o.threads = 2;
  o.perturb_initial_state = perturb;
  return o;
}

TEST(MonteCarlo, TrialsAreDeterministicAndThePerturbationChangesThem) {
  const MonteCarloOptions on = ShortLmMap(true), off = ShortLmMap(false);
  const TrialResult a = RunMonteCarloTrial(on, 2), b = RunMonteCarloTrial(on, 2);
  ASSERT_TRUE(a.ok) << a.failure;
  EXPECT_EQ(a.final_td_error_s, b.final_td_error_s);
  EXPECT_EQ(a.nees_imu, b.nees_imu);
  const TrialResult c = RunMonteCarloTrial(off, 2);
  ASSERT_TRUE(c.ok) << c.failure;
  EXPECT_EQ(a.true_td_s, c.true_td_s);  // same simulation and calibration draws
  EXPECT_NE(a.nees_imu, c.nees_imu);    // different initial state
}

// perturb_extrinsics off: the initial extrinsic guess is the truth, every other draw of the
// trial (true td, the simulation) stays the one of the perturbed trial.
TEST(MonteCarlo, ExtrinsicsStartAtTheTruthWhenNotPerturbed) {
  MonteCarloOptions on = ShortLmMap(true);
  MonteCarloOptions off = on;
  off.perturb_extrinsics = false;
  const MonteCarloTrialSetup a = SetUpMonteCarloTrial(on, 3), b = SetUpMonteCarloTrial(off, 3);
  ASSERT_TRUE(a.failure.empty() && b.failure.empty());
  const CameraImuCalibration& truth = b.run.truth.calib;
  EXPECT_LT(b.guess.q_C_I.angularDistance(truth.q_C_I), 1e-12);
  EXPECT_LT((b.guess.p_C_I - truth.p_C_I).norm(), 1e-12);
  EXPECT_GT(a.guess.q_C_I.angularDistance(truth.q_C_I), 1e-4);  // ~1 deg per axis
  EXPECT_GT((a.guess.p_C_I - truth.p_C_I).norm(), 1e-3);        // ~10 cm per axis
  EXPECT_EQ(a.run.truth.calib.td_s, b.run.truth.calib.td_s);
  ASSERT_EQ(a.run.dataset.frames.size(), b.run.dataset.frames.size());
  EXPECT_EQ(a.run.dataset.frames[5].features.front().uv_px,
            b.run.dataset.frames[5].features.front().uv_px);
}

// Map mode observes the whole IMU state, so errors drawn from the prior are corrected and
// the second-half NEES stays near its dimension (15, 6, 1) with or without them.
TEST(MonteCarlo, ShortMapRunIsConsistentFromAPerturbedStart) {
  for (bool perturb : {false, true}) {
    const MonteCarloSummary s = RunMonteCarlo(ShortLmMap(perturb));
    EXPECT_EQ(s.trials_ok, 6) << "perturb " << perturb;
    EXPECT_GT(s.nees_imu, 5.0) << "perturb " << perturb;
    EXPECT_LT(s.nees_imu, 40.0) << "perturb " << perturb;
    EXPECT_LT(s.nees_td, 4.0) << "perturb " << perturb;
    EXPECT_LT(s.rmse_td_ms, 1.5) << "perturb " << perturb;
    EXPECT_LT(s.rmse_p_I_m, 0.3) << "perturb " << perturb;
  }
}

// ks-board1 with the calibration known (td fixed at td_s, both ways) and the start at the truth.
MonteCarloOptions KnownCalibrationBoard(int trials, double td_s) {
  MonteCarloOptions o = MonteCarloDefaults("ks-board1");
  o.trials = trials;
  o.seed = 1;
  o.threads = 2;
  o.perturb_initial_state = false;
  o.fixed_td = true;
  o.fixed_td_s = td_s;
  o.initial_td_s = td_s;
  o.extrinsic_rotation_sigma_rad = 0;
  o.extrinsic_translation_sigma_m = 0;
  o.estimator.estimate_td = false;
  o.estimator.estimate_extrinsics = false;
  return o;
}

// A board scenario (landmarks in the board frame B, the board away from G's origin): the
// filter's world frame has the board's origin, and the truth is compared in that frame. With
// the calibration known and the start at the truth, every trial stays on track and the
// position error stays small (before, the truth was taken in the simulator's G: every trial
// "diverged" or lost track within 2 s).
TEST(MonteCarlo, BoardScenarioIsJudgedInTheBoardOriginFrame) {
  const MonteCarloSummary s = RunMonteCarlo(KnownCalibrationBoard(4, 0.025));
  EXPECT_EQ(s.trials_ok, 4);
  EXPECT_LT(s.rmse_p_I_m, 0.05);
}

// The map mode's first window on a board seen close up (docs/math/map_update.md, "Process
// noise in the first window"): with the IMU noise between the window's frames and the state
// modelled, the filter is consistent (IMU NEES ~15 of 15); without it (the model before
// session 10) the board's corners are taken to fix the gyro bias: NEES 45 on these trials.
TEST(MonteCarlo, BoardFirstWindowIsConsistentWithItsProcessNoise) {
  MonteCarloOptions o = KnownCalibrationBoard(8, 0.0);
  const MonteCarloSummary with = RunMonteCarlo(o);
  EXPECT_EQ(with.trials_ok, 8);
  EXPECT_GT(with.nees_imu, 9.0);
  EXPECT_LT(with.nees_imu, 21.0);
  o.estimator.update.first_window_process_noise = false;
  const MonteCarloSummary without = RunMonteCarlo(o);
  EXPECT_GT(without.nees_imu, 30.0);
}

// The board scenarios' own protocol (td drawn, extrinsics 1 deg / 2 cm off, the start as a
// board initialiser gives it): every trial converges and stays near consistent (20-trial
// runs give extrinsics NEES 5.4-6.7 of 6, one 8.5; before session 10, 22-28 with 4-5 of 20
// trials lost).
TEST(MonteCarlo, BoardProtocolConvergesConsistently) {
  MonteCarloOptions o = MonteCarloDefaults("ks-board2");
  o.trials = 8;
  o.seed = 3;
  o.threads = 2;
  const MonteCarloSummary s = RunMonteCarlo(o);
  EXPECT_EQ(s.trials_ok, 8);
  EXPECT_LT(s.nees_imu, 25.0);
  EXPECT_LT(s.nees_extrinsics, 12.0);
  EXPECT_LT(s.nees_td, 2.5);
  EXPECT_LT(s.rmse_td_ms, 0.5);
}

}  // namespace
}  // namespace tdvio

// The first MSCKF update: it spans msckf.first_update_clones clones, not the whole (longer)
// window (docs/math/msckf.md, "First window"), and its Gauss-Newton iterations have a step
// control (msckf.max_step_halvings; "Iterated update").
#include <algorithm>
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "eval/monte_carlo.h"

namespace tdvio {
namespace {

// qs-vio, seed 2, true td 5 ms started at 0, 15 clones; 3 s cover the first update and the
// second after it.
MonteCarloOptions LongWindowQsVio(int first_update_clones) {
  MonteCarloOptions o = MonteCarloDefaults("qs-vio");
  o.estimator.mode = FilterMode::kMsckf;
  o.estimator.msckf.max_clones = 15;
  o.estimator.msckf.first_update_clones = first_update_clones;
  o.fixed_td = true;
  o.fixed_td_s = 0.005;
  o.sim.duration_s = 3.0;
  o.trials = 10;
  o.seed = 2;
  o.threads = 2;
  return o;
}

// The largest |final td error| / final td sigma over the trials (infinite if one failed).
double WorstTdErrorSigmas(const MonteCarloSummary& s) {
  double worst = 0.0;
  for (const TrialResult& t : s.trials) {
    worst = std::max(worst, t.ok ? std::abs(t.final_td_error_s) / t.final_td_sigma_s : INFINITY);
  }
  return worst;
}

TEST(FirstUpdateClones, DefaultIsElevenAndValidated) {
  EstimatorOptions o;
  EXPECT_EQ(o.msckf.first_update_clones, 11);
  o.msckf.first_update_clones = 1;
  EXPECT_NE(o.msckf.validate().find("first_update_clones"), std::string::npos);
  o.msckf.first_update_clones = 0;  // = max_clones
  EXPECT_EQ(o.msckf.validate(), "");
}

TEST(FirstUpdateClones, LongWindowFirstUpdatesConverge) {
  const MonteCarloSummary on = RunMonteCarlo(LongWindowQsVio(11));
  ASSERT_EQ(on.trials_ok, 10);
  EXPECT_LT(WorstTdErrorSigmas(on), 5.0);
  EXPECT_LT(on.nees_imu, 40.0);
  // The first update over all 15 clones (the previous behaviour): before the step control,
  // Gauss-Newton from the prior-sized errors of a 1.5 s window did not converge in trial 9
  // (IMU NEES 145,000 when measured). Reported, not asserted: which trial fails, if any,
  // depends on the draws.
  const MonteCarloSummary all = RunMonteCarlo(LongWindowQsVio(15));
  std::cout << "IMU NEES with the first update at 11 / at 15 clones: " << on.nees_imu << " / "
            << all.nees_imu << "; worst td error " << WorstTdErrorSigmas(on) << " / "
            << WorstTdErrorSigmas(all) << " sigma\n";
}

// qs-vio seed 1 trial 12 (td 5 ms, 15 clones): the first Gauss-Newton step from the prior
// moves the clones so far (velocity) that at the new iterate all 68 triangulated tracks of
// the first update lie behind the camera. Without step control the update was dropped and
// the filter never recovered its yaw (IMU NEES 348 over 2-4 s, 603 over 15-30 s).
TEST(StepControl, AnIterateThatLosesTheTracksIsPulledBack) {
  MonteCarloOptions o = LongWindowQsVio(11);
  o.seed = 1;
  o.first_trial = 12;
  o.trials = 1;
  o.threads = 1;
  o.sim.duration_s = 4.0;
  const MonteCarloSummary on = RunMonteCarlo(o);
  o.estimator.msckf.max_step_halvings = 0;
  // The window velocity solve (session 9) rescues this trial as well (the re-run whose first
  // update lost its tracks is run again with the velocity corrected): off, to show the step
  // control on its own.
  o.estimator.msckf.window_velocity_solve = false;
  const MonteCarloSummary off = RunMonteCarlo(o);
  ASSERT_EQ(on.trials_ok, 1);
  // Without it the trial diverges, which the Monte Carlo's truth check (or the filter's own
  // health monitor) flags: it is no longer an ok trial.
  ASSERT_EQ(off.trials.size(), 1u);
  const TrialResult& t = off.trials[0];
  ASSERT_GT(t.samples, 0) << t.failure;
  EXPECT_NE(t.outcome, TrialOutcome::kOk);
  const double off_nees = t.nees_imu / t.samples;
  std::cout << "trial 12, IMU NEES over 2-4 s: step control " << on.nees_imu << ", none "
            << off_nees << " (" << TrialOutcomeName(t.outcome) << ": " << t.failure << ")\n";
  EXPECT_LT(on.nees_imu, 40.0);
  EXPECT_GT(off_nees, 3.0 * on.nees_imu);
}

}  // namespace
}  // namespace tdvio

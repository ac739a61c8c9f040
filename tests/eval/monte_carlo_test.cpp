// Monte Carlo driver (eval/monte_carlo.h): trials are deterministic in (options, index); the
// initial IMU state is drawn from the estimator's init prior around the truth when
// perturb_initial_state is on (so the NEES is a fair test from the first frame), and is the
// truth otherwise; a short lm-map run stays consistent either way.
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

}  // namespace
}  // namespace tdvio

// Re-linearising the MSCKF's first window (filter/first_window.h): the recorder's rules,
// and on short qs-vio Monte Carlo runs started 30 ms from the true td, that re-running the
// first window at the first update's td removes the second-order td error the clones kept
// (IMU NEES over 2.5-5 s: 45 without, 19 with, on 100 trials; 17 started at the true td).
// At 2 sigma of the prior (qs-vio ±100 ms): the re-runs repeated until td settles, and the
// coarse td search, on trials that diverged silently before (session 8).
#include "filter/first_window.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "eval/monte_carlo.h"

namespace tdvio {
namespace {

CameraFrame FrameAt(int64_t t_ns) {
  CameraFrame f;
  f.t_ns = t_ns;
  return f;
}

TEST(FirstWindowRecorder, RelinearizesOnceWhenTdMovedEnough) {
  FirstWindowRecorder r(true, 10, 0.001);
  r.Start(InitGuess(), 0.0, FrameAt(1));
  EXPECT_TRUE(r.recording());
  r.Add(FrameAt(2));
  r.Add(FrameAt(3));
  EXPECT_EQ(r.last_frame_t_ns(), 3);
  EXPECT_TRUE(r.ShouldRelinearize(0.030));
  EXPECT_FALSE(r.recording());
  const std::vector<CameraFrame> frames = r.BeginPass(0.030);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames.front().t_ns, 1);
  EXPECT_TRUE(r.relinearized());
  // One pass allowed (the default): no second, whatever the re-run's update did.
  EXPECT_FALSE(r.ShouldRepeat(0.5));
  // Never a second window, even if started again.
  r.Start(InitGuess(), 0.0, FrameAt(4));
  EXPECT_FALSE(r.recording());
  EXPECT_FALSE(r.ShouldRelinearize(0.5));
}

TEST(FirstWindowRecorder, RepeatsWhileTheReRunMovesTdAndPassesRemain) {
  FirstWindowRecorder r(true, 10, 0.001, 3);
  r.Start(InitGuess(), 0.0, FrameAt(1));
  r.Add(FrameAt(2));
  ASSERT_TRUE(r.ShouldRelinearize(0.045));
  EXPECT_EQ(r.BeginPass(0.045).size(), 2u);
  // The re-run at 45 ms moved td to 96.7 ms: again, with the same frames.
  EXPECT_TRUE(r.ShouldRepeat(0.0967));
  EXPECT_EQ(r.BeginPass(0.0967).size(), 2u);
  // ... that one to 100.5 ms: again; the third pass is the last allowed.
  EXPECT_TRUE(r.ShouldRepeat(0.1005));
  EXPECT_EQ(r.BeginPass(0.1005).size(), 2u);
  EXPECT_EQ(r.passes(), 3);
  EXPECT_FALSE(r.ShouldRepeat(0.2));
  EXPECT_EQ(r.last_frame_t_ns(), 0);  // released
}

TEST(FirstWindowRecorder, ResumesWhenTheReRunHasNotUpdatedYet) {
  FirstWindowRecorder r(true, 10, 0.001, 5);
  r.Start(InitGuess(), 0.0, FrameAt(1));
  r.Add(FrameAt(2));
  ASSERT_TRUE(r.ShouldRelinearize(-0.076));
  r.BeginPass(-0.076);
  r.Resume();  // the first frame fell before the guess: the re-run's update comes later
  EXPECT_TRUE(r.recording());
  r.Add(FrameAt(3));
  EXPECT_EQ(r.last_frame_t_ns(), 3);
  EXPECT_TRUE(r.ShouldRelinearize(-0.0976));  // compared with the pass's td
  EXPECT_EQ(r.BeginPass(-0.0976).size(), 3u);
  EXPECT_EQ(r.passes(), 2);
}

TEST(FirstWindowRecorder, StopsRepeatingWhenTheReRunBarelyMovesTd) {
  FirstWindowRecorder r(true, 10, 0.001, 5);
  r.Start(InitGuess(), 0.0, FrameAt(1));
  ASSERT_TRUE(r.ShouldRelinearize(0.0967));
  r.BeginPass(0.0967);
  EXPECT_TRUE(r.ShouldRepeat(0.1005));   // moved 3.8 ms
  r.BeginPass(0.1005);
  EXPECT_FALSE(r.ShouldRepeat(0.10053));  // moved 0.03 ms: converged
  EXPECT_EQ(r.passes(), 2);
  EXPECT_EQ(r.last_frame_t_ns(), 0);
}

TEST(FirstWindowRecorder, KeepsTheWindowWhenTdBarelyMoved) {
  FirstWindowRecorder r(true, 10, 0.001);
  r.Start(InitGuess(), 0.010, FrameAt(1));
  r.Add(FrameAt(2));
  EXPECT_FALSE(r.ShouldRelinearize(0.0105));
  EXPECT_FALSE(r.recording());
  EXPECT_FALSE(r.relinearized());
}

TEST(FirstWindowRecorder, StopsBeyondItsBoundAndWhenDisabled) {
  FirstWindowRecorder r(true, 3, 0.001);
  r.Start(InitGuess(), 0.0, FrameAt(1));
  r.Add(FrameAt(2));
  r.Add(FrameAt(3));
  EXPECT_TRUE(r.recording());
  r.Add(FrameAt(4));  // a fourth frame: no first update within the bound
  EXPECT_FALSE(r.recording());
  EXPECT_FALSE(r.ShouldRelinearize(0.030));
  FirstWindowRecorder off(false, 10, 0.001);
  off.Start(InitGuess(), 0.0, FrameAt(1));
  EXPECT_FALSE(off.recording());
  EXPECT_FALSE(off.ShouldRelinearize(0.030));
}

TEST(TdSearchGrid, CoversThePriorNearestFirst) {
  const std::vector<double> g = TdSearchGrid(0.010, 0.050, 3.0, 0.5);
  ASSERT_EQ(g.size(), 13u);
  EXPECT_DOUBLE_EQ(g[0], 0.010);
  EXPECT_DOUBLE_EQ(g[1], 0.035);
  EXPECT_DOUBLE_EQ(g[2], -0.015);
  EXPECT_NEAR(g[11], 0.160, 1e-12);
  EXPECT_NEAR(g[12], -0.140, 1e-12);
  EXPECT_EQ(TdSearchGrid(0.0, 0.050, 1.0, 0.4).size(), 5u);  // k = 0, ±1, ±2 (0.8 sigma)
  EXPECT_TRUE(TdSearchGrid(0.0, 0.050, 0.0, 0.5).empty());
  EXPECT_TRUE(TdSearchGrid(0.0, 0.0, 3.0, 0.5).empty());
}

TEST(FirstWindowRecorder, SearchesOnceExtraFramesAfterAFailedFirstUpdate) {
  FirstWindowRecorder r(true, 20, 0.001, 5);
  r.Start(InitGuess(), 0.0, FrameAt(1));
  r.Add(FrameAt(2));
  EXPECT_FALSE(r.ShouldSearch(false, 2));  // not attempted yet
  r.Add(FrameAt(3));
  EXPECT_FALSE(r.ShouldSearch(true, 2));   // attempted at 3 frames: wait for 5
  r.Add(FrameAt(4));
  EXPECT_FALSE(r.ShouldSearch(true, 2));
  r.Add(FrameAt(5));
  EXPECT_TRUE(r.ShouldSearch(true, 2));
  EXPECT_EQ(r.frames().size(), 5u);
  EXPECT_TRUE(r.recording());               // until a run is chosen (BeginPass)
  r.Add(FrameAt(6));
  EXPECT_FALSE(r.ShouldSearch(true, 2));   // once only
  // No search after a re-linearisation pass.
  FirstWindowRecorder q(true, 20, 0.001, 5);
  q.Start(InitGuess(), 0.0, FrameAt(1));
  ASSERT_TRUE(q.ShouldRelinearize(0.05));
  q.BeginPass(0.05);
  q.Resume();
  EXPECT_FALSE(q.ShouldSearch(true, 0));
}

MonteCarloOptions ShortQsVio(bool relinearize) {
  MonteCarloOptions o = MonteCarloDefaults("qs-vio");
  o.estimator.mode = FilterMode::kMsckf;
  o.fixed_td = true;
  o.fixed_td_s = 0.030;
  o.sim.duration_s = 5.0;  // the NEES is averaged over 2.5-5 s
  o.trials = 12;
  o.seed = 3;
  o.threads = 2;
  o.estimator.msckf.relinearize_first_window = relinearize;
  return o;
}

// The IMU NEES averaged over every trial that ran to the end (ok or flagged by the truth).
double AllTrialsImuNees(const MonteCarloSummary& s) {
  double sum = 0;
  int n = 0;
  for (const TrialResult& t : s.trials) {
    if (t.outcome == TrialOutcome::kFailed) continue;
    sum += t.nees_imu;
    n += t.samples;
  }
  return n > 0 ? sum / n : std::nan("");
}

TEST(FirstWindowRelinearization, RemovesTheEarlyOverconfidenceOfALargeTdOffset) {
  const MonteCarloSummary off = RunMonteCarlo(ShortQsVio(false));
  const MonteCarloSummary on = RunMonteCarlo(ShortQsVio(true));
  ASSERT_EQ(off.trials_failed, 0);
  ASSERT_EQ(on.trials_ok, 12);
  // Without the re-run the truth flags some trials as diverged (3 of 12 when measured): the
  // early overconfidence this removes.
  EXPECT_GT(off.trials_silent + off.trials_lost, 0);
  const double off_nees = AllTrialsImuNees(off);
  EXPECT_LT(on.nees_imu, 0.7 * off_nees) << "on " << on.nees_imu << " off " << off_nees;
  std::cout << "IMU NEES over 2.5-5 s: re-linearised " << on.nees_imu << ", not " << off_nees
            << " (" << off.trials_silent + off.trials_lost << " of 12 flagged)\n";
  EXPECT_LT(on.nees_imu, 30.0);
  EXPECT_LT(on.rmse_td_ms, off.rmse_td_ms);  // off: over its ok trials only
  // Started at the true td, the first update moves td little (at most a few trials pass
  // the 1 ms threshold): about the same NEES either way, and as low as after the re-run.
  MonteCarloOptions at_truth = ShortQsVio(true);
  at_truth.initial_td_s = 0.030;
  MonteCarloOptions at_truth_off = ShortQsVio(false);
  at_truth_off.initial_td_s = 0.030;
  const MonteCarloSummary a = RunMonteCarlo(at_truth), b = RunMonteCarlo(at_truth_off);
  EXPECT_NEAR(a.nees_imu, b.nees_imu, 0.1 * b.nees_imu);
  EXPECT_LT(on.nees_imu, 1.3 * b.nees_imu) << "at the true td: " << b.nees_imu;
}

// One qs-vio trial at a fixed true td (the protocol of docs/RESULTS.md §3, "The MSCKF's
// basin"), traced: the td estimate and sigma at 2 s (the first window is 1 s; its re-runs
// and the search are done by 1.3 s) and the trial's outcome.
struct FirstUpdate {
  double td_ms = std::nan("");
  double sigma_ms = std::nan("");
  TrialOutcome outcome = TrialOutcome::kFailed;
};

FirstUpdate QsVioTrial(int seed, int trial, double true_td_ms, int passes, double search_sigmas,
                       double linear_range_sigma = 0.5, bool window_velocity = true) {
  MonteCarloOptions o = MonteCarloDefaults("qs-vio");
  o.estimator.mode = FilterMode::kMsckf;
  o.fixed_td = true;
  o.fixed_td_s = 1e-3 * true_td_ms;
  o.seed = seed;
  o.first_trial = trial;
  o.trials = 1;
  o.estimator.msckf.relinearize_passes = passes;
  o.estimator.msckf.td_search_sigmas = search_sigmas;
  o.estimator.msckf.relinearize_linear_range_sigma = linear_range_sigma;
  o.estimator.msckf.window_velocity_solve = window_velocity;
  o.trace_dir = ::testing::TempDir() + "first_window_s" + std::to_string(seed) + "_" +
                std::to_string(trial) + "_" + std::to_string(passes) + "_" +
                std::to_string(static_cast<int>(search_sigmas)) + "_" +
                std::to_string(static_cast<int>(10 * linear_range_sigma)) +
                (window_velocity ? "_v" : "");
  std::filesystem::create_directories(o.trace_dir);
  const MonteCarloSummary s = RunMonteCarlo(o);
  FirstUpdate out;
  EXPECT_EQ(s.trials.size(), 1u);
  if (s.trials.empty()) return out;
  out.outcome = s.trials[0].outcome;
  std::ifstream f(o.trace_dir + "/trial_" + std::to_string(trial) + ".csv");
  std::string line;
  std::getline(f, line);  // t_s,status,td_ms,td_sigma_ms,...
  while (std::getline(f, line)) {
    std::stringstream ls(line);
    std::string t, status, td, sigma;
    std::getline(ls, t, ',');
    std::getline(ls, status, ',');
    std::getline(ls, td, ',');
    std::getline(ls, sigma, ',');
    if (std::stod(t) >= 2.0 - 1e-9) {
      out.td_ms = std::stod(td);
      out.sigma_ms = std::stod(sigma);
      break;
    }
  }
  return out;
}

// Seed 1, +100 ms (2 sigma of the 50 ms prior), trial 38: the first window's first update
// from td 0 uses one track (67 of 86 fail to triangulate) and lands at 45 ± 15 ms; one re-run
// at 45 ms lands 4.4 sigma short (96.68 ± 0.75 ms, IMU NEES 220) and the trial diverged
// silently (session 6; at 2 s 98.21 ± 0.47 ms). Re-run until td settles (45 -> 96.7 ->
// 100.5 ms): within 3 sigma at 2 s (100.8 ± 0.35 ms).
TEST(FirstWindowPasses, ReRunUntilTdSettlesAtTwoSigmaOfThePrior) {
  const FirstUpdate once = QsVioTrial(1, 38, 100.0, 1, 0.0);
  EXPECT_GT(std::abs(once.td_ms - 100.0), 3.0 * once.sigma_ms) << once.td_ms << " ± " << once.sigma_ms;
  EXPECT_NE(once.outcome, TrialOutcome::kOk);
  const FirstUpdate passes = QsVioTrial(1, 38, 100.0, 5, 0.0);
  EXPECT_LT(std::abs(passes.td_ms - 100.0), 3.0 * passes.sigma_ms)
      << passes.td_ms << " ± " << passes.sigma_ms;
  EXPECT_EQ(passes.outcome, TrialOutcome::kOk);
}

// Seed 1, -100 ms, trial 20: the re-run at -76 ms leaves the frame before the initial guess
// out, so its first update comes a frame later than the recorded window; the recording goes
// on and the window is run again (before: one re-run only, -97.6 ± 0.5 ms, silent).
TEST(FirstWindowPasses, GoOnWhenTdMovedBackLeavesAFrameOut) {
  const FirstUpdate once = QsVioTrial(1, 20, -100.0, 1, 0.0);
  EXPECT_GT(std::abs(once.td_ms + 100.0), 3.0 * once.sigma_ms) << once.td_ms << " ± " << once.sigma_ms;
  const FirstUpdate passes = QsVioTrial(1, 20, -100.0, 5, 0.0);
  EXPECT_LT(std::abs(passes.td_ms + 100.0), 3.0 * passes.sigma_ms)
      << passes.td_ms << " ± " << passes.sigma_ms;
  EXPECT_EQ(passes.outcome, TrialOutcome::kOk);
}

// Seed 3, +100 ms, trial 52: the first update from td 0 lands at 77.8 ms, the re-run there
// at 100.41 ± 0.78 ms. The next re-run, at 100.41 ms, finds no usable track in its window
// (70 of 85 points behind a camera: the 1.2 m/s initial velocity error) and its later
// updates on 3-12 tracks end 4.6 sigma off. The run before had moved td by 22.6 ms, within
// the linear range (0.5 prior sigma): it is kept. (The window velocity solve, which would
// rescue the re-run too, is off here: the rule on its own.)
TEST(FirstWindowPasses, DiscardAReRunWithoutAUsableFirstUpdate) {
  const FirstUpdate kept = QsVioTrial(3, 52, 100.0, 5, 3.0, 0.0, false);
  EXPECT_GT(std::abs(kept.td_ms - 100.0), 3.0 * kept.sigma_ms) << kept.td_ms << " ± " << kept.sigma_ms;
  EXPECT_NE(kept.outcome, TrialOutcome::kOk);
  const FirstUpdate discarded = QsVioTrial(3, 52, 100.0, 5, 3.0, 0.5, false);
  EXPECT_LT(std::abs(discarded.td_ms - 100.0), 3.0 * discarded.sigma_ms)
      << discarded.td_ms << " ± " << discarded.sigma_ms;
  EXPECT_EQ(discarded.outcome, TrialOutcome::kOk);
}

// Seed 1, +100 ms, trial 97, and -100 ms, trial 46: at td 0 no track of the first window is
// usable (64 / 74 fail to triangulate, the rest gated): no first update, a loss at 2.1 s
// and a silent divergence after the recovery. The coarse td search runs the window over
// 0 ± 150 ms and starts from the run that used the most tracks.
TEST(CoarseTdSearch, StartsAWindowWithoutAUsableTrack) {
  for (const auto& [trial, td_ms] : {std::pair<int, double>{97, 100.0}, {46, -100.0}}) {
    const FirstUpdate off = QsVioTrial(1, trial, td_ms, 5, 0.0);
    EXPECT_NE(off.outcome, TrialOutcome::kOk) << "trial " << trial;
    const FirstUpdate on = QsVioTrial(1, trial, td_ms, 5, 3.0);
    EXPECT_LT(std::abs(on.td_ms - td_ms), 3.0 * on.sigma_ms)
        << "trial " << trial << ": " << on.td_ms << " ± " << on.sigma_ms;
    EXPECT_EQ(on.outcome, TrialOutcome::kOk) << "trial " << trial;
  }
}

// Seed 2, +60 ms, trial 73: a start with a 0.94 m/s velocity error (across the motion). The
// first update from td 0 lands at 54.08 ± 0.77 ms; the re-run there finds 70 of 81 points
// behind a camera (at 60 ms, the true td, 72) and lives on 2-12-track updates: at 2 s
// 58.12 ± 0.50 ms, then the extrinsics NEES 66-74 over 2.9-6 s, silent (session 8). With the
// guess's velocity error solved from the failed run's bearings (filter/window_velocity.h)
// the re-run uses 73 tracks: 60.22 ± 0.31 ms at 2 s, ok.
TEST(WindowVelocitySolve, RescuesAReRunWhosePointsAreBehindTheCameras) {
  const FirstUpdate off = QsVioTrial(2, 73, 60.0, 5, 3.0, 0.5, false);
  EXPECT_GT(std::abs(off.td_ms - 60.0), 3.0 * off.sigma_ms) << off.td_ms << " ± " << off.sigma_ms;
  EXPECT_NE(off.outcome, TrialOutcome::kOk);
  const FirstUpdate on = QsVioTrial(2, 73, 60.0, 5, 3.0, 0.5, true);
  EXPECT_LT(std::abs(on.td_ms - 60.0), 3.0 * on.sigma_ms) << on.td_ms << " ± " << on.sigma_ms;
  EXPECT_EQ(on.outcome, TrialOutcome::kOk);
}

}  // namespace
}  // namespace tdvio

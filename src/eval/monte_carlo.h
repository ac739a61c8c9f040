// Monte Carlo accuracy and consistency of the estimator on simulated scenarios, in the
// protocol of Li & Mourikis sec. 7.2 (RMSE and NEES averaged over all trials and over the
// second half of each trajectory, after the uncertainty has reached steady state).
//
// Each trial i simulates the scenario with seed (seed, i), draws the initial calibration
// guess around the truth (extrinsic errors ~ N(0, sigma^2) per axis, td of the run), runs the
// estimator from ground truth (the paper's simulations do) and compares every processed
// frame's estimate with the truth at the state's IMU time.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "tdvio/core/constants.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/calib/tdicp_bootstrap.h"
#include "sim/random.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"

namespace tdvio {

struct MonteCarloOptions {
  std::string scenario = "lm-map";
  int trials = 50;
  /// Index of the first trial: trials first_trial .. first_trial + trials - 1 (each with its
  /// own seed, so one trial of a run can be replayed alone).
  int first_trial = 0;
  uint64_t seed = 1;
  int threads = 1;

  /// True td of each trial: fixed_td_s when set (>= -1 s), else ~ N(td_mean_s, td_sigma_s^2)
  /// for a constant-td scenario; drift scenarios keep their td model.
  bool fixed_td = false;
  double fixed_td_s = 0.0;
  double td_mean_s = 0.0;
  double td_sigma_s = 0.050;
  /// The estimator's initial td guess (the protocols start from 0; the true td is above).
  double initial_td_s = 0.0;
  /// Error of the initial extrinsic guess (per axis); the estimator's priors match them.
  double extrinsic_rotation_sigma_rad = 1.0 * kPi / 180.0;
  double extrinsic_translation_sigma_m = 0.10;
  /// Off: the initial extrinsic guess is the truth (the priors keep the sigmas above), to
  /// tell the extrinsics' start from their updates in a consistency study.
  bool perturb_extrinsics = true;
  /// The initial IMU state (attitude about G x, y, z; position; velocity; biases) drawn
  /// from the estimator's ground-truth init prior (estimator.init.groundtruth_sigma_*,
  /// which MonteCarloDefaults sets to the initialiser's sigmas: set those keys in a config
  /// to change the initial error) around the truth, so that the
  /// NEES tests what the filter claims from the first frame on. Off: initialised exactly
  /// at the truth while claiming the prior's sigmas, which biases the NEES low in the
  /// directions that never become observable (VIO yaw and position).
  bool perturb_initial_state = true;

  sim::SimulationConfig sim;  ///< filled from the scenario (and a YAML override)
  EstimatorOptions estimator;
  /// Each trial starts the filter from TD-ICP on its own recording (tdvio_replay
  /// --bootstrap tdicp: board source in map mode, else tracks), with its priors.
  bool bootstrap_tdicp = false;
  TdIcpBootstrapOptions bootstrap;

  /// When not empty: every trial writes its per-frame trace, trace_dir/trial_<index>.csv
  /// (t_s from the first frame, status, td estimate, sigma and truth, position and attitude
  /// error, IMU NEES, observations used and gated, MSCKF tracks given / used / gated /
  /// failing triangulation, linearisations), for the diagnosis of one trial.
  std::string trace_dir;

  /// Truth-based divergence (the filter never sees it): a trial diverged when, for
  /// diverged_hold_s, every frame has the NEES of its IMU state or of its extrinsics above
  /// diverged_nees_per_dof times the dimension, or its td error beyond diverged_td_sigmas of
  /// the filter's td sigma; the onset is the first frame of that stretch. Without known
  /// landmarks (MSCKF: VIO) the IMU part is the observable one, tilt, velocity and biases
  /// (11 dof): position and yaw are a gauge the sensors cannot see, and after a loss the
  /// re-initialised filter starts a new one. A consistent filter's 15-dof NEES exceeds 150
  /// with probability ~1e-25 per frame, its td error 5 sigma with ~6e-7.
  double diverged_nees_per_dof = 10.0;
  double diverged_td_sigmas = 5.0;
  double diverged_hold_s = 1.0;

  std::string validate() const;
};

/// Protocol defaults of a named scenario (paper conditions): sim config, td draw,
/// perturbations, estimator priors and td model. Throws InputError for an unknown name.
MonteCarloOptions MonteCarloDefaults(const std::string& scenario);

/// Blocks of the per-block NEES (each block's error against its marginal covariance):
/// attitude about G's x-y (roll-pitch, 2), about G's z (yaw, 1), p_G_I, v_G_I, gyro bias,
/// accel bias (3 each), then q_C_I and p_C_I (3 each).
constexpr int kNeesBlocks = 8;
/// Names and dimensions of the NEES blocks, in order.
const char* NeesBlockName(int block);
int NeesBlockDim(int block);

/// How a trial ended (MonteCarloSummary counts each).
enum class TrialOutcome {
  kOk,             ///< ran to the end, never reported lost, the truth agrees
  kLost,           ///< the filter reported lost track (health monitor) at least once
  kSilentDiverged, ///< the truth says it diverged and the filter never reported it
  kFailed,         ///< stopped, threw, or produced nothing to evaluate
};
const char* TrialOutcomeName(TrialOutcome outcome);

/// Per-trial outcome.
struct TrialResult {
  int index = 0;
  bool ok = false;         ///< outcome == kOk: the trial enters the RMSE and NEES averages
  TrialOutcome outcome = TrialOutcome::kFailed;
  std::string failure;     ///< why, when !ok (estimator stopped, never initialised, lost...)
  /// The filter's own verdict (Estimator::health()): losses and recoveries, the first
  /// loss's time [s from the first frame] (nan: never) and reason.
  int losses = 0, recoveries = 0;
  double first_lost_s = std::nan("");
  std::string lost_reason;
  bool lost_at_end = false;  ///< still lost at the end (no recovery since the last loss)
  /// The truth's verdict (MonteCarloOptions::diverged_*): onset [s from the first frame]
  /// of the first divergence (nan: none), and whether the estimate was diverged at the
  /// first loss (a loss the truth does not confirm is a false alarm).
  bool truth_diverged = false;
  double truth_diverged_s = std::nan("");
  bool false_alarm = false;
  /// First loss - truth onset when the truth confirms the first loss [s] (nan otherwise).
  double detection_delay_s = std::nan("");
  double true_td_s = 0;    ///< true td at the last frame
  double final_td_error_s = 0;  ///< estimate - truth at the last processed frame
  double final_td_sigma_s = 0;
  int frames_used = 0;
  int64_t observations_rejected = 0;
  /// With bootstrap_tdicp: whether TD-ICP answered, and its td and rotation errors.
  bool bootstrapped = false;
  double bootstrap_td_error_s = std::nan("");
  double bootstrap_rotation_error_deg = std::nan("");
  // Sums over the second half (for RMSE / NEES averages over trials).
  int samples = 0;
  double sq_td_s2 = 0, sq_p_m2 = 0, sq_q_rad2 = 0, sq_v_mps2 = 0, sq_pci_m2 = 0, sq_qci_rad2 = 0;
  double nees_imu = 0, nees_ext = 0, nees_td = 0;
  std::array<double, kNeesBlocks> nees_block{};  ///< sums over the second half
  /// SLAM landmarks (mode slam): sums over the landmarks in the state at each frame of the
  /// second half, of |p_G_f error|^2 and of each landmark's 3-dof NEES.
  int64_t landmark_samples = 0;
  double sq_pf_m2 = 0, nees_landmarks = 0;
  double wall_s = 0;
};

struct MonteCarloSummary {
  MonteCarloOptions options;
  std::vector<TrialResult> trials;
  int trials_ok = 0;
  /// Outcome counts (they add up to the trials), the lost trials that recovered (not lost
  /// at the end), false alarms (first losses the truth
  /// did not confirm), and the detection delay of the losses the truth confirmed
  /// (first loss - truth onset; median and max over those trials, nan when none).
  int trials_lost = 0, trials_silent = 0, trials_failed = 0, trials_recovered = 0;
  int false_alarms = 0;
  double detection_delay_median_s = std::nan(""), detection_delay_max_s = std::nan("");
  // RMSE over all good trials and their second halves.
  double rmse_td_ms = 0, rmse_p_I_m = 0, rmse_q_I_deg = 0, rmse_v_I_mps = 0, rmse_p_CI_m = 0,
         rmse_q_CI_deg = 0;
  double nees_imu = 0, nees_extrinsics = 0, nees_td = 0;
  /// Per-block NEES averages (kNeesBlocks; expected value: the block's dimension).
  std::array<double, kNeesBlocks> nees_block{};
  /// SLAM landmarks (mode slam; nan otherwise): position RMSE and mean 3-dof NEES over the
  /// landmarks in the state at the frames of the second halves.
  double rmse_p_f_m = std::nan(""), nees_landmarks = std::nan("");
  double final_td_rmse_ms = 0;
  double wall_s = 0;
};

/// What a trial runs on: the simulated run (td drawn for the trial), the initial calibration
/// guess (truth perturbed by the options' sigmas, td = initial_td_s), and the trial's
/// perturbation stream after those draws; failure non-empty when the simulation failed.
/// The filter's trials (RunMonteCarloTrial) and the batch calibration's
/// (eval/batch_monte_carlo.h) start from the same setup.
struct MonteCarloTrialSetup {
  sim::SimulationConfig sim;
  sim::SimulatedRun run;
  CameraImuCalibration guess;
  sim::SimRng rng{0, sim::RngStream::kImuNoise};
  std::string failure;
};
MonteCarloTrialSetup SetUpMonteCarloTrial(const MonteCarloOptions& options, int index);

/// Runs one trial (deterministic in options and index).
TrialResult RunMonteCarloTrial(const MonteCarloOptions& options, int index);

/// Runs all trials on options.threads joined worker threads and averages.
MonteCarloSummary RunMonteCarlo(const MonteCarloOptions& options);

/// Table beside the paper's figures (where the paper has them for this scenario).
void PrintMonteCarloTable(const MonteCarloSummary& summary, std::ostream& os);

/// JSON with keys rmse.td_ms, rmse.p_I_m, rmse.q_I_deg, rmse.v_I_mps, rmse.p_CI_m,
/// rmse.q_CI_deg, rmse.p_f_m, nees.imu, nees.extrinsics, nees.td, nees.landmarks, per-trial
/// final td errors.
void WriteMonteCarloJson(const MonteCarloSummary& summary, std::ostream& os);

}  // namespace tdvio

// Options of the tdvio EKF (Li & Mourikis, IJRR 2014, sec. 4): priors, td model, noise,
// gating, propagation limits and initialisation. Defaults in code; `validate()` returns ""
// or the reason; LoadEstimatorOptions() reads YAML strictly (unknown key or bad type ->
// InputError naming the file and the key); Print() dumps the effective configuration.
// YAML layout: see config/estimator.yaml and PrintEstimatorOptions (same keys).
#pragma once

#include <ostream>
#include <Eigen/Core>
#include <string>

namespace tdvio {

enum class FilterMode { kMap, kMsckf, kSlam };
enum class TdModel { kConstant, kRandomWalk };          ///< sec. 4.2, eq. 12 or t_d' = n_d
enum class InitMode { kStatic, kGroundTruth };
enum class LandmarkFrame { kWorld, kBoard };             ///< map landmarks given in G or in B

/// Where the clone blocks and H_f of a track are linearised (docs/math/msckf.md,
/// "First-estimate Jacobians" and "Observability-constrained Jacobians").
enum class MsckfJacobians {
  kFej = 0,  ///< at the clones' first estimates (FEJ): exact gauge, stale H_f if clones move
  kCurrent,  ///< at the current estimates: H_f matches the triangulation, gauge leaks
  /// At the current estimates, then per track the minimal change of [H_x | H_f] that
  /// annihilates the gauge (global yaw + translation) built from the clones' first
  /// estimates: H* = H - H N (N^T N)^-1 N^T (Hesch et al. 2014 OC-EKF).
  kOc,
};
const char* MsckfJacobiansName(MsckfJacobians j);          ///< "fej" | "current" | "oc"
bool ParseMsckfJacobians(const std::string& s, MsckfJacobians* j);  ///< false if unknown

std::string FilterModeName(FilterMode m);                ///< "map" | "msckf" | "slam"
std::string TdModelName(TdModel m);                      ///< "constant" | "random_walk"
std::string InitModeName(InitMode m);                    ///< "static" | "groundtruth"
bool ParseFilterMode(const std::string& s, FilterMode* m);
bool ParseTdModel(const std::string& s, TdModel* m);
bool ParseInitMode(const std::string& s, InitMode* m);

/// Initial uncertainty and the static-initialisation window.
struct InitOptions {
  InitMode mode = InitMode::kStatic;
  /// kStatic: PnP poses of the frames over this window (with the initial extrinsics and td)
  /// give the pose, the velocity (fit of the positions) and, in board mode, gravity (the
  /// accelerometer rotated into B by the PnP orientation and averaged); the filter starts
  /// at the window's last frame. Exact at rest, good for motion that averages out.
  double static_window_s = 1.0;
  int min_static_samples = 10;         ///< IMU samples needed in the window (board mode)
  // Static init: sigmas of the PnP pose itself; the errors it inherits from the initial
  // extrinsics, td and board gravity are added with their correlations.
  double sigma_roll_pitch_rad = 0.02;  ///< per axis about G x, y
  double sigma_yaw_rad = 0.02;         ///< about G z
  double sigma_position_m = 0.05;
  double sigma_velocity_mps = 0.5;
  double sigma_gyro_bias_rad_s = 0.01;
  double sigma_accel_bias_mps2 = 0.1;
  double sigma_board_gravity_rad = 0.035;  ///< R_G_B error about G x and y (board mode)
  /// Ground-truth init (mode kGroundTruth): the prior is the truth's own uncertainty, not an
  /// initialiser's (OpenVINS' initialize_with_gt: 1e-4 I). Components the ground truth does
  /// not have (velocity, biases) keep the sigmas above. The Monte Carlo protocols set these
  /// to the sigmas above and draw the initial error from them (eval/monte_carlo.h).
  double groundtruth_sigma_attitude_rad = 0.01;  ///< per axis about G
  double groundtruth_sigma_position_m = 0.01;
  double groundtruth_sigma_velocity_mps = 0.01;
  double groundtruth_sigma_gyro_bias_rad_s = 0.01;
  double groundtruth_sigma_accel_bias_mps2 = 0.01;
  /// MSCKF static init (no map): the IMU window [t - static_window_s, t] before the frame's
  /// IMU time t counts as "at rest" when the standard deviation of the specific-force
  /// norm is below this; else initialisation waits (docs/math/msckf.md, "Integration").
  double max_static_accel_std_mps2 = 0.3;
  /// MSCKF static init: wait for the start of motion (docs/math/static_init.md). The filter
  /// starts at the first frame whose last motion_window_s of IMU data departs from the
  /// rest before it (mean rate by more than motion_gyro_threshold_rad_s, or mean specific
  /// force by more than motion_accel_threshold_mps2), from the state at rest estimated over
  /// the static_window_s that end motion_margin_s before that short window, propagated to
  /// the frame with the IMU. The rest window must pass the specific-force test above and
  /// have all its motion_window_s sub-window means within the thresholds. While at rest
  /// nothing is observable to VIO (no parallax) and the uncertainty of an early start
  /// grows unchecked, so the first dynamic frames are linearised far off (issue #5).
  bool wait_for_motion = false;
  double motion_window_s = 0.1;
  double motion_margin_s = 0.1;
  double motion_gyro_threshold_rad_s = 0.03;
  double motion_accel_threshold_mps2 = 0.3;

  /// The IMU prior's sigmas (attitude about G x, y, z; p; v; bg; ba) of a static init, or of
  /// a ground-truth init that has (or lacks) velocity and biases.
  Eigen::Matrix<double, 15, 1> PriorSigmas(bool ground_truth, bool has_velocity,
                                           bool has_biases) const;

  std::string validate() const;
};

/// MSCKF mode (Li & Mourikis 2014 sec. 5.2; docs/math/msckf.md): clone window, track
/// gating, triangulation. YAML section `msckf:`.
struct MsckfModeOptions {
  /// Clone window N. 15 since session 5 (docs/RESULTS.md §8): with the gauge-keeping
  /// re-anchoring, the step control and an 11-clone first update, the longer window is as
  /// consistent as 11 and more accurate; 11 was OpenVINS' default and ours before.
  int max_clones = 15;
  double pixel_sigma_px = 0.0;       ///< > 0: own pixel sigma; 0: update.pixel_sigma_px
  double gating_probability = 0.95;  ///< chi-square gate per track (dof 2M-3), in (0, 1)
  int min_track_length = 3;          ///< observations with a clone, >= 2
  /// A track ends (and is used) at this many observations; 0: max_clones. At most
  /// max_clones + 1: the update sees that many clones (the new one and the window), so such
  /// a track ends when its oldest observation would be marginalised (docs/math/msckf.md,
  /// "Integration": better on the corridor and the EuRoC early start, not yet the default).
  int max_track_length = 0;
  /// First-estimate Jacobians in propagation (Phi at the IMU's first estimates), and the
  /// clones' first estimates kept; needed by jacobians fej and oc.
  bool use_fej = true;
  /// Measurement Jacobians of the update (docs/math/msckf.md): fej (at the clones' first
  /// estimates), current (at the current estimates; the gauge leaks), oc (current, then
  /// constrained to the first-estimate gauge). YAML `jacobians: fej | current | oc`; the
  /// older `use_fej: false` alone means `current` (and no propagation FEJ).
  MsckfJacobians jacobians = MsckfJacobians::kOc;
  /// The first update waits until the clone window is full (max_clones clones): tracks
  /// that end before are kept and used then, all in one update. Early updates on the 2-3
  /// short, low-parallax tracks that end first, with P still dominated by the priors (td,
  /// velocity, extrinsics), are far outside the linear regime (docs/math/msckf.md,
  /// "First window"); no clone is marginalised before, so nothing is lost.
  bool defer_first_update = true;
  /// Clones the deferred first update waits for: min(first_update_clones, max_clones); 0 means
  /// max_clones. The first update corrects prior-sized errors by Gauss-Newton; the longer
  /// the window it spans, the larger and less linear those errors (0.5 m/s velocity prior:
  /// 0.55 m over 11 clones at 10 Hz, 0.75 m over 15) and the less reliably it converges
  /// (docs/math/msckf.md, "First window"). Later windows are longer (max_clones).
  int first_update_clones = 11;
  /// Iterated EKF updates (re-triangulate and re-linearise at the updated clones, up to
  /// `update_iterations` linearisations; docs/math/msckf.md, "Iterated update"): the first
  /// update corrects prior-sized errors (velocity 0.5 m/s over a 1 s window = decimetres)
  /// far outside the linear regime. The first update always iterates; the next ones, up to
  /// the `iterated_updates`-th, only if their plain correction exceeds
  /// `iterate_min_correction_sigma` prior sigmas in some state component.
  /// iterated_updates = 0 or update_iterations = 1: plain EKF updates.
  int iterated_updates = 1000000;
  int update_iterations = 12;  // qs-vio seed 1 trial 40 at td 30 ms diverges with 8 (oc)
  double iterate_min_correction_sigma = 1.0;
  /// An update iterates only if re-linearising once moves its correction by at least this
  /// many prior sigmas (else the plain FEJ update; the corridor's first update is linear).
  double iterate_linear_tolerance_sigma = 0.2;
  /// Step control of the iterated update (MsckfIterationOptions::max_step_halvings): an
  /// iterate that leaves fewer than half the tracks usable is pulled half way back, up to
  /// this many times in a row; 0: off.
  int max_step_halvings = 4;
  /// When first estimates are re-anchored at the current values (msckf_mode.cpp: after the
  /// warm-up's update and after iterated updates), move the covariance with the gauge
  /// (StateHelper::ReanchorFirstEstimates, docs/math/msckf.md "Re-anchoring the first
  /// estimates"): 0 never, 1 except after the warm-up (default), 2 always.
  int reanchor_keep_gauge = 1;
  /// Re-run the first window after the first update if that update moved td by more than
  /// relinearize_min_td_change_s: the initial state is rebuilt with td at the update's value
  /// and the clones are taken again, at nearly the right times (filter/first_window.h,
  /// docs/math/msckf.md "Re-linearising the first window"). Once per run.
  bool relinearize_first_window = true;
  double relinearize_min_td_change_s = 0.001;
  /// Full positive-semi-definiteness check of P after the updates (StateHelper's tolerant
  /// check accepts the exact singularity a fresh clone brings, docs/math/error_state.md)...
  bool check_covariance_pd = true;
  /// ... at every full_check_interval-th update (the cheap O(n^2) test runs at every one;
  /// CovarianceCheckOptions). The full test costs ~10% of a 15-clone update.
  int full_check_interval = 10;
  // Triangulation (update/triangulation.h). The reprojection threshold is in normalised
  // image units and looser than the standalone default: the gate does outliers.
  double min_parallax_deg = 0.29;
  double max_reprojection_error = 0.03;
  double min_depth_m = 0.05;
  double max_depth_m = 500.0;

  std::string validate() const;  ///< "" or the reason, naming msckf.<key>
};

struct EstimatorOptions {
  FilterMode mode = FilterMode::kMap;  ///< kMap or kMsckf (kSlam not implemented)

  // What is estimated (a variable not estimated is held at its initial value).
  bool estimate_td = true;
  bool estimate_extrinsics = true;

  // Priors (sigmas of the initial guess; wide enough for a hand-measured guess).
  double prior_td_sigma_s = 0.030;
  double prior_extrinsic_rotation_sigma_rad = 5.0 * 3.14159265358979323846 / 180.0;
  double prior_extrinsic_translation_sigma_m = 0.05;  ///< per axis

  // Time-offset model (sec. 4.2).
  TdModel td_model = TdModel::kConstant;
  double td_random_walk_sigma = 0.0;   ///< [s/sqrt(s)], > 0 with kRandomWalk

  // Update (sec. 4.3).
  double pixel_sigma_px = 1.0;
  double timestamp_jitter_sigma_s = 0.0;  ///< eq. 32; 0 disables
  double gating_probability = 0.99;       ///< per-observation chi-square gate (2 dof)
  double min_depth_m = 0.05;

  // Propagation (sec. 4.2, 4.4).
  double max_imu_gap_s = 0.05;   ///< larger gaps between IMU samples are reported
  double gravity_mps2 = 9.81;    ///< g_G = (0, 0, -gravity_mps2)
  /// Multiplies the white-noise densities of the IMU yaml (gyro and accelerometer; not the
  /// bias random walks). Datasheet or Allan-variance densities describe a sensor at rest;
  /// in motion, unmodelled scale-factor, misalignment and vibration errors add to them. The
  /// replay warns when the chi-square gate's rate says the model is too optimistic.
  double imu_noise_scale = 1.0;

  /// Frames waiting for IMU coverage (t_cam + td_hat beyond the newest IMU sample); the
  /// oldest is dropped (and counted) beyond this.
  int max_pending_frames = 50;
  /// Check the whole covariance by Cholesky after each update (else only its diagonal).
  /// Map mode only; the MSCKF has its own (msckf.check_covariance_pd).
  bool check_covariance_pd = true;

  InitOptions init;
  MsckfModeOptions msckf;

  /// "" when valid, else the reason (names the offending option).
  std::string validate() const;
  /// The effective configuration, in the YAML layout accepted by LoadEstimatorOptions.
  void Print(std::ostream& os) const;
};

/// Reads options from a YAML file; keys not given keep their defaults. Throws InputError
/// naming the file and key for an unknown key, a bad type or a bad enum value, and
/// (after loading) if validate() fails.
/// `base`: the options the keys given override (a protocol's defaults, say).
EstimatorOptions LoadEstimatorOptions(const std::string& path,
                                      const EstimatorOptions& base = EstimatorOptions());
/// Same, from YAML text; `source` names it in error messages.
EstimatorOptions ParseEstimatorOptions(const std::string& yaml_text,
                                       const std::string& source = "<string>",
                                       const EstimatorOptions& base = EstimatorOptions());

}  // namespace tdvio

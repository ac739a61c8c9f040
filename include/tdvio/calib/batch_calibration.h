// Batch (offline, maximum-likelihood) spatio-temporal camera-IMU calibration on a board
// recording: discrete IMU states at the frames joined by preintegrated IMU factors and bias
// random walks, board corners observed at t_cam + td with td a parameter, the extrinsics
// T_C_I, gravity in the board frame; Ceres with a sparse solver (SuiteSparse) and a robust
// loss; the covariance of td and the extrinsics from the solution.
// The motion may instead be a continuous-time B-spline (options.motion = kSpline, Kalibr's
// model: the IMU samples as the spline's rate and specific force, the biases as splines).
// Derivation, the choice of discrete states as the default, the spline's parametrisation,
// and the approximations: docs/math/batch_calibration.md.
//
// Usage:
//   BatchSeed seed = BatchSeedFromCamchain(calib);          // or from the filter / TD-ICP
//   BatchCalibrationResult r = CalibrateBatch(dataset, noise, seed, BatchCalibrationOptions{});
//   r.calib (td_s, q_C_I, p_C_I), r.sigmas, r.covariance, r.reprojection ...
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/core/dataset.h"
#include "tdvio/core/options_table.h"
#include "tdvio/io/kalibr.h"

namespace tdvio {

enum class BatchLinearSolver { kSparseNormalCholesky, kSparseSchur };
inline constexpr OptionChoice<BatchLinearSolver> kBatchLinearSolverChoices[] = {
    {BatchLinearSolver::kSparseNormalCholesky, "sparse_normal_cholesky"},
    {BatchLinearSolver::kSparseSchur, "sparse_schur"}};

/// The IMU model (Kalibr's names): white noise and bias random walk only ("calibrated"), plus
/// scale and misalignment of both sensors, plus the accelerometers' size effect. Layout of the
/// intrinsics (ImuIntrinsicsVector): S_g row-major (9; w = (I + S_g) w_m - bg), S_a upper
/// triangular (0,0) (0,1) (0,2) (1,1) (1,2) (2,2) (6; a = (I + S_a) a_m - ba - size effect),
/// r_y (3), r_z (3): the y and z accelerometers' positions relative to the x one [m].
enum class BatchImuModel { kCalibrated, kScaleMisalignment, kScaleMisalignmentSizeEffect };
inline constexpr OptionChoice<BatchImuModel> kBatchImuModelChoices[] = {
    {BatchImuModel::kCalibrated, "calibrated"},
    {BatchImuModel::kScaleMisalignment, "scale-misalignment"},
    {BatchImuModel::kScaleMisalignmentSizeEffect, "scale-misalignment-size-effect"}};
inline constexpr int kImuIntrinsicsDim = 21;
inline constexpr int kSizeEffectOffset = 15;
using ImuIntrinsicsVector = Eigen::Matrix<double, kImuIntrinsicsDim, 1>;

/// What an IMU sample is: the signal at its stamp, or its mean over the sample period
/// (an averaging IMU, the simulator's default output).
enum class BatchImuSamples { kPoint, kAverage };
inline constexpr OptionChoice<BatchImuSamples> kBatchImuSamplesChoices[] = {
    {BatchImuSamples::kPoint, "point"}, {BatchImuSamples::kAverage, "average"}};

enum class BatchImuInterpolation { kLinear, kCubic };
inline constexpr OptionChoice<BatchImuInterpolation> kBatchImuInterpolationChoices[] = {
    {BatchImuInterpolation::kLinear, "linear"}, {BatchImuInterpolation::kCubic, "cubic"}};

/// The motion model between the frames (docs/math/batch_calibration.md): discrete IMU states
/// at the frames joined by preintegrated IMU factors, or a continuous-time B-spline pose
/// (Kalibr's model; the IMU samples as its angular rate and specific force, the biases as
/// splines).
enum class BatchMotionModel { kDiscrete, kSpline };
inline constexpr OptionChoice<BatchMotionModel> kBatchMotionModelChoices[] = {
    {BatchMotionModel::kDiscrete, "discrete"}, {BatchMotionModel::kSpline, "spline"}};

enum class BatchRobustLoss { kNone, kHuber, kCauchy };
inline constexpr OptionChoice<BatchRobustLoss> kBatchRobustLossChoices[] = {
    {BatchRobustLoss::kNone, "none"}, {BatchRobustLoss::kHuber, "huber"},
    {BatchRobustLoss::kCauchy, "cauchy"}};

struct BatchCalibrationOptions {
  double corner_sigma_px = 1.0;       ///< detector noise of a corner, per axis [px]
  /// Multiplies both white-noise densities of imu.yaml (1: as published).
  double imu_noise_scale = 1.0;
  /// Multiplies both random walks of imu.yaml.
  double imu_random_walk_scale = 1.0;
  BatchRobustLoss robust_loss = BatchRobustLoss::kHuber;
  /// Where the loss leaves the quadratic, in corner sigmas.
  double robust_loss_sigmas = 3.0;
  double gravity_mps2 = 9.81;
  bool estimate_td = true;
  bool estimate_extrinsics = true;
  BatchImuModel imu_model = BatchImuModel::kCalibrated;
  BatchMotionModel motion = BatchMotionModel::kDiscrete;
  /// motion spline: knots per second of the pose spline (Kalibr's kalibr_calibrate_imu_camera:
  /// 100), of the bias splines (Kalibr: 50), and the splines' order (degree + 1; Kalibr: 6).
  double spline_knots_per_s = 100.0;
  double spline_bias_knots_per_s = 50.0;
  int spline_order = 6;
  /// The readings between samples (docs/math/batch_calibration.md): a Catmull-Rom cubic
  /// through the samples, integrated in imu_substeps sub-steps per sample interval; with
  /// imu_samples average, the samples' box average is undone first.
  BatchImuInterpolation imu_interpolation = BatchImuInterpolation::kCubic;
  int imu_substeps = 4;
  BatchImuSamples imu_samples = BatchImuSamples::kPoint;
  /// Zero-mean priors of the intrinsics (keep weakly excited components near nominal).
  double intrinsics_prior_sigma = 0.02;    ///< of each S_g, S_a entry
  double size_effect_prior_sigma_m = 0.05; ///< of each r_y, r_z component [m]
  int min_corners_per_frame = 6;      ///< frames with fewer corners are left out
  int max_iterations = 50;            ///< Levenberg-Marquardt iterations per solve
  /// Solves with the nodes re-placed at t_cam + td after each (the first-order motion of a
  /// node to the capture time is exact only at dt = 0); stops when td moved less than
  /// relinearize_td_s.
  int max_solves = 4;
  double relinearize_td_s = 2e-6;
  BatchLinearSolver linear_solver = BatchLinearSolver::kSparseNormalCholesky;
  int threads = 2;
  bool compute_covariance = true;
  /// An observation counts as an outlier in the report when its residual exceeds this many
  /// corner sigmas (the robust loss down-weights it either way).
  double outlier_report_sigmas = 5.0;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("corner_sigma_px", s.corner_sigma_px, OptionRange::Positive(),
            "corner detection noise per axis [px]");
    t.Field("imu_noise_scale", s.imu_noise_scale, OptionRange::Positive(),
            "factor on both IMU white-noise densities");
    t.Field("imu_random_walk_scale", s.imu_random_walk_scale, OptionRange::Positive(),
            "factor on both IMU bias random walks");
    t.Choice("robust_loss", s.robust_loss, kBatchRobustLossChoices,
             "robust loss on the corner residuals");
    t.Field("robust_loss_sigmas", s.robust_loss_sigmas, OptionRange::Positive(),
            "scale of the robust loss [corner sigmas]");
    t.Field("gravity_mps2", s.gravity_mps2, OptionRange::Closed(9.7, 9.9),
            "magnitude of gravity [m/s^2]");
    t.Field("estimate_td", s.estimate_td, OptionRange::Any(), "estimate the time offset");
    t.Field("estimate_extrinsics", s.estimate_extrinsics, OptionRange::Any(),
            "estimate T_cam_imu");
    t.Choice("imu_model", s.imu_model, kBatchImuModelChoices,
             "IMU intrinsics estimated (Kalibr's IMU models)");
    t.Choice("motion", s.motion, kBatchMotionModelChoices,
             "motion model: discrete states with preintegration, or a B-spline");
    t.Field("spline_knots_per_s", s.spline_knots_per_s, OptionRange::Closed(1.0, 1000.0),
            "pose spline knots per second (motion spline)");
    t.Field("spline_bias_knots_per_s", s.spline_bias_knots_per_s, OptionRange::Closed(0.1, 1000.0),
            "bias spline knots per second (motion spline)");
    t.Field("spline_order", s.spline_order, OptionRange::Closed(4, 6),
            "order (degree + 1) of the splines: 4 or 6 (motion spline)");
    t.Require(s.spline_order == 4 || s.spline_order == 6, "spline_order", "be 4 or 6");
    t.Require(s.motion == BatchMotionModel::kDiscrete || s.imu_samples == BatchImuSamples::kPoint,
              "imu_samples", "be point with motion spline (samples are the spline's values)");
    t.Require(s.motion == BatchMotionModel::kDiscrete || s.imu_model == BatchImuModel::kCalibrated,
              "imu_model", "be calibrated with motion spline (the spline has no IMU intrinsics)");
    t.Choice("imu_interpolation", s.imu_interpolation, kBatchImuInterpolationChoices,
             "IMU readings between samples");
    t.Field("imu_substeps", s.imu_substeps, OptionRange::Closed(1, 32),
            "integration sub-steps per IMU sample interval");
    t.Choice("imu_samples", s.imu_samples, kBatchImuSamplesChoices,
             "an IMU sample is the value at its stamp (point) or its period's mean (average)");
    t.Require(s.imu_samples == BatchImuSamples::kPoint ||
                  s.imu_interpolation == BatchImuInterpolation::kCubic,
              "imu_samples", "be point with imu_interpolation linear");
    t.Field("intrinsics_prior_sigma", s.intrinsics_prior_sigma, OptionRange::Positive(),
            "prior sigma of each scale / misalignment entry");
    t.Field("size_effect_prior_sigma_m", s.size_effect_prior_sigma_m, OptionRange::Positive(),
            "prior sigma of each accelerometer position component [m]");
    t.Field("min_corners_per_frame", s.min_corners_per_frame, OptionRange::AtLeast(4),
            "frames with fewer corners are left out");
    t.Field("max_iterations", s.max_iterations, OptionRange::AtLeast(1),
            "solver iterations per solve");
    t.Field("max_solves", s.max_solves, OptionRange::AtLeast(1),
            "solves with the nodes re-placed at t_cam + td");
    t.Field("relinearize_td_s", s.relinearize_td_s, OptionRange::Positive(),
            "re-place the nodes when td moved more than this [s]");
    t.Choice("linear_solver", s.linear_solver, kBatchLinearSolverChoices,
             "Ceres linear solver (SuiteSparse)");
    t.Field("threads", s.threads, OptionRange::Closed(1, 64), "solver threads");
    t.Field("compute_covariance", s.compute_covariance, OptionRange::Any(),
            "covariance of td and the extrinsics");
    t.Field("outlier_report_sigmas", s.outlier_report_sigmas, OptionRange::Positive(),
            "residuals above this many sigmas are reported as outliers");
  }
  /// "" when valid, else the reason naming the key.
  std::string validate() const;
};

/// One IMU state of a seed trajectory, in the board frame B, at IMU time t_ns.
struct BatchSeedState {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_B_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_B_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_B_I = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_mps2 = Eigen::Vector3d::Zero();
};

/// Where the batch starts. `calib` gives the intrinsics (fixed), the initial T_C_I and td.
/// Without a trajectory, the IMU poses come from a PnP of every frame through the seed's
/// T_C_I and td, velocities from their differences, biases 0; without g_B, gravity is
/// the mean of the specific force rotated into B by those poses (docs/math/batch_calibration.md,
/// "Seeding"). A TD-ICP seed sets td and q_C_I alone.
struct BatchSeed {
  std::string source;               ///< "camchain", "filter", "tdicp", ... (reported)
  CameraImuCalibration calib;
  std::vector<BatchSeedState> trajectory;  ///< sorted by t_ns; may be empty
  std::optional<Eigen::Vector3d> g_B;      ///< gravity in B [m/s^2]
};

/// The seed of a Kalibr camchain (its T_cam_imu and timeshift_cam_imu).
BatchSeed BatchSeedFromCamchain(const CameraImuCalibration& calib);

/// Residual statistics of one sensor (Kalibr's report): of the residual norm per
/// observation, in its unit (px for the corners; sigmas for the whitened IMU factors).
struct BatchResidualStats {
  int64_t count = 0;
  double mean = 0, rms = 0, median = 0, p95 = 0, max = 0;
  Eigen::Vector2d mean_uv = Eigen::Vector2d::Zero();  ///< corners: mean per axis [px]
  Eigen::Vector2d std_uv = Eigen::Vector2d::Zero();   ///< corners: std per axis [px]
  int64_t outliers = 0;  ///< above outlier_report_sigmas
};

struct BatchCalibrationResult {
  CameraImuCalibration calib;        ///< intrinsics of the seed, the estimated T_C_I and td
  CameraImuCalibration seed_calib;   ///< where it started
  /// 1-sigma of td, of the rotation of T_C_I (tangent: q_C_I Exp(dphi_I), components in I)
  /// and of p_C_I; zero when not computed.
  CameraImuSigmas sigmas;
  /// Covariance of [dphi_I (3), p_C_I (3), td (1)] (same tangent).
  Eigen::Matrix<double, 7, 7> covariance = Eigen::Matrix<double, 7, 7>::Zero();
  bool covariance_ok = false;
  Eigen::Vector3d g_B = Eigen::Vector3d::Zero();
  BatchImuModel imu_model = BatchImuModel::kCalibrated;
  /// The readings between samples (docs/math/batch_calibration.md): a Catmull-Rom cubic
  /// through the samples, integrated in imu_substeps sub-steps per sample interval; with
  /// imu_samples average, the samples' box average is undone first.
  BatchImuInterpolation imu_interpolation = BatchImuInterpolation::kCubic;
  int imu_substeps = 4;
  BatchImuSamples imu_samples = BatchImuSamples::kPoint;
  BatchMotionModel motion = BatchMotionModel::kDiscrete;
  /// motion spline: the splines' order, knot rates and numbers of control points.
  int spline_order = 0;
  double spline_knots_per_s = 0, spline_bias_knots_per_s = 0;
  int64_t spline_pose_knots = 0, spline_bias_knots = 0;
  ImuIntrinsicsVector imu_intrinsics = ImuIntrinsicsVector::Zero();  ///< zero when not estimated
  ImuIntrinsicsVector imu_intrinsics_sigma = ImuIntrinsicsVector::Zero();
  std::vector<BatchSeedState> trajectory;  ///< the estimated IMU states at t_cam + td
  BatchResidualStats reprojection_seed;    ///< corners at the seed [px]
  BatchResidualStats reprojection;         ///< corners at the solution [px]
  /// Whitened IMU residuals [sigma]: preintegration factors (9 dof, motion discrete) or
  /// samples (gyro + accelerometer, 6 dof, motion spline).
  BatchResidualStats imu;
  int64_t frames_used = 0, frames_skipped = 0, corners_used = 0;
  int solves = 0, iterations = 0;
  double cost_seed = 0, cost_final = 0;
  /// 2 cost / (residuals - parameters): 1 for a consistent noise model (robust loss aside).
  double reduced_chi2 = 0;
  bool converged = false;
  std::string message;          ///< the solver's last summary line
  double wall_s = 0, solve_s = 0, covariance_s = 0;
};

/// Called with a line of progress (solve i, cost, td ...).
using BatchProgress = std::function<void(const std::string&)>;

/// Refines `seed` over the whole recording: `data` needs IMU samples, frames with corner
/// observations (feature_id = landmark id) and the board corners in `data.landmarks`
/// (frame B). Throws InputError when the data cannot make a problem (no landmarks, fewer
/// than 3 usable frames, IMU not covering the frames) or the options are invalid.
BatchCalibrationResult CalibrateBatch(const Dataset& data, const ImuNoise& noise,
                                      const BatchSeed& seed,
                                      const BatchCalibrationOptions& options,
                                      const BatchProgress& progress = {});

}  // namespace tdvio

// A Monte Carlo over measurement-noise draws on one recorded simulated dataset
// (features.csv + landmarks.csv + ground truth + the true calibration): each trial replaces
// every feature observation by its true pixel plus N(0, sigma^2) per axis
// (eval/feature_renoise.h) and replays the filter over the same trajectory and IMU record
// (pipeline/replay.h), set up as tdvio_replay does. The recorded data is replayed once too,
// so the summary says where the recorded noise draw falls among the trials'.
//
// Per run: ATE without alignment and with position + yaw alignment (eval/trajectory_error.h,
// of the IMU pose after every processed frame at the state's IMU time, as tdvio_replay's
// trajectory_tum.txt), final td error and sigma, extrinsic errors (eval/calibration_error.h)
// and the final yaw sigma. tdvio_dataset_montecarlo is the command-line front end.
#pragma once

#include <cstdint>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/filter/estimator_options.h"
#include "tdvio/io/dataset.h"
#include "eval/feature_renoise.h"

namespace tdvio {
namespace eval {

/// "Not computed" in the structs below.
inline constexpr double kNotComputed = std::numeric_limits<double>::quiet_NaN();

/// Where the inputs came from, as given to the program: written to the JSON's "inputs"
/// only, not used by the run.
struct DatasetMonteCarloSources {
  std::string dataset, camchain, imu, config, truth;
};

struct DatasetMonteCarloOptions {
  EstimatorOptions estimator;  ///< mode, init mode (groundtruth: GroundTruthInitSample)...
  CameraImuCalibration guess;  ///< the estimator's initial calibration (intrinsics included)
  /// The true calibration: T_C_I and td_s give the true pixels and the errors; its
  /// intrinsics (must be valid) are the true pixels' camera model.
  CameraImuCalibration truth;
  ImuNoise noise;
  int trials = 20;
  /// Trial i's noise seed: SplitMix64(seed * 0x9E3779B97F4A7C15 + i).
  uint64_t seed = 1;
  int threads = 2;  ///< joined worker threads; each run has its own data and estimator
  double pixel_sigma_px = 1.0;  ///< sigma of the new pixel noise per axis [px]
  FeatureTruthOptions truth_pixels;  ///< ground-truth interpolation (cubic), T_G_B, depth
  double end_s = 0.0;  ///< stop each replay this long after the first IMU sample (0: all) [s]
  DatasetMonteCarloSources sources;

  /// "" when valid, else the reason (naming the field).
  std::string validate() const;
};

/// Outcome of one replay (a re-noised trial or the recorded data). NaN where not computed.
struct DatasetMonteCarloTrial {
  std::string name;  ///< "recorded" or the trial index
  int index = -1;    ///< -1: recorded
  uint64_t noise_seed = 0;
  bool ok = false;
  std::string failure;  ///< why, when !ok (DiagnoseRun, an exception, re-noising)
  RenoiseCounts counts;
  double ate_none_m = kNotComputed, ate_posyaw_m = kNotComputed;
  double ate_posyaw_deg = kNotComputed;  ///< rotation RMSE of the posyaw alignment
  double td_error_ms = kNotComputed, td_sigma_ms = kNotComputed;
  double ext_rot_deg = kNotComputed, ext_trans_mm = kNotComputed;
  /// Log(R_C_I_est R_C_I_true^T) [deg] and p_C_I est - truth [mm] (a bias shows in the mean).
  Eigen::Vector3d ext_rot_vec_deg = Eigen::Vector3d::Constant(kNotComputed);
  Eigen::Vector3d ext_trans_vec_mm = Eigen::Vector3d::Constant(kNotComputed);
  double yaw_sigma_deg = kNotComputed;
  int64_t frames_used = 0;
  double wall_s = 0;
};

/// Mean, median, p10 / p90 (linear interpolation between order statistics, numpy's default),
/// min and max of a sample; NaN (n = 0) for an empty one.
struct Distribution {
  int n = 0;
  double mean = kNotComputed, median = kNotComputed;
  double p10 = kNotComputed, p90 = kNotComputed;
  double min = kNotComputed, max = kNotComputed;
};

/// p in [0, 1]; NaN for an empty v.
double Percentile(std::vector<double> v, double p);
Distribution Describe(const std::vector<double>& v);
/// Fraction of v strictly below x; NaN when v is empty or x is not finite.
double FractionBelow(const std::vector<double>& v, double x);

/// One per-run scalar over the ok trials, and where the recorded run falls.
struct MetricSummary {
  std::string label;     ///< table label, e.g. "ATE none [m]"
  std::string json_key;  ///< e.g. "ate_none_m"
  Distribution trials;
  double recorded = kNotComputed;  ///< the recorded run's value
  /// FractionBelow(the ok trials' values, recorded).
  double recorded_fraction_below = kNotComputed;
};

struct DatasetMonteCarloSummary {
  DatasetMonteCarloOptions options;
  FeatureModelCheck model_check;  ///< recorded vs true pixels
  DatasetMonteCarloTrial recorded;
  std::vector<DatasetMonteCarloTrial> trials;  ///< in index order
  int trials_ok = 0;
  /// In order: ate_none_m, ate_posyaw_m, ate_posyaw_rot_deg, yaw_sigma_deg,
  /// extrinsic_rotation_error_deg, extrinsic_translation_error_mm.
  std::vector<MetricSummary> metrics;
  double td_error_rmse_ms = kNotComputed;  ///< over the ok trials' final td errors
  /// Over the ok trials (zero when none is ok).
  Eigen::Vector3d mean_ext_rot_vec_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_ext_trans_vec_mm = Eigen::Vector3d::Zero();
  double wall_s = 0;  ///< of all runs
  /// The metric with this json_key; throws std::out_of_range if there is none.
  const MetricSummary& Metric(const std::string& json_key) const;
};

/// Computes the true pixels and the model check, then runs the recorded replay and
/// options.trials re-noised ones on options.threads joined worker threads. Deterministic in
/// (dataset, options) except for the wall times. A run that fails is a row with ok = false.
/// Throws InputError when options.validate() fails, when `dataset` has no feature
/// observations (naming its features.csv), or as ComputeTruePixels does.
DatasetMonteCarloSummary RunDatasetMonteCarlo(const Dataset& dataset,
                                              const DatasetMonteCarloOptions& options);

/// The model check, one row per run (recorded first), the distributions, the mean extrinsic
/// error vectors, the td RMSE and the failures.
void PrintDatasetMonteCarlo(const DatasetMonteCarloSummary& summary, std::ostream& os);

/// JSON: inputs, model_check, summary (trials_ok, one object per metric, td_error_rmse_ms,
/// mean error vectors, wall_s), recorded, trials[]. Ends with a newline.
void WriteDatasetMonteCarloJson(const DatasetMonteCarloSummary& summary, std::ostream& os);

}  // namespace eval
}  // namespace tdvio

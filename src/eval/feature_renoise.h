// Re-noising the feature measurements of a recorded simulated dataset: a Monte Carlo over
// measurement-noise draws on one fixed trajectory and IMU record.
//
// The true pixel of an observation of landmark l in the frame stamped t_cam (camera clock):
//   the image was taken at IMU time t = t_cam + td (docs/DESIGN.md; Li & Mourikis 2014, eq. 1:
//   t_imu = t_cam + t_d), the ground-truth IMU pose T_G_I(t) is interpolated (cubic by
//   default: 4-point Lagrange through the two samples on either side, in p and in the
//   rotation vectors Log(q_a^-1 q_k) about the sample a before t; or linear/slerp as
//   InterpolateGroundTruth), and
//   p_C = T_C_I * T_G_I(t)^-1 * T_G_B * p_B(l),  uv = CameraModel::Project(p_C)
//   (pinhole + distortion, the model the estimator uses; Li & Mourikis eq. 24's h()).
// Landmarks are in G (T_G_B = identity) unless FeatureTruthOptions::T_G_B says otherwise.
// td is one constant (the truth's td_s); a drifting td is not modelled here.
//
// CheckFeatureModel compares the recorded pixels with these true ones (is the dataset's
// measurement model ours?); RenoiseFeatures replaces them by truth + N(0, sigma^2) per axis.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/io/dataset.h"

namespace tdvio {
namespace eval {

enum class GroundTruthInterpolation {
  /// InterpolateGroundTruth (linear in p, slerp in q). On the 292 s OpenVINS corridor
  /// (100 Hz ground truth) it is off by 0.019 px RMS, 0.2 px max against cubic: small, but
  /// systematic (it follows the motion) where the pixel noise is not.
  kLinear,
  /// 4-point Lagrange (third order); linear where a frame has no second sample on a side.
  kCubic,
};

struct FeatureTruthOptions {
  GroundTruthInterpolation interpolation = GroundTruthInterpolation::kCubic;
  /// Pose of the landmark frame in G (identity: landmarks.csv is in G).
  Eigen::Isometry3d T_G_B = Eigen::Isometry3d::Identity();
  /// A point closer than this in front of the camera is a projection failure [m].
  double min_depth_m = 1e-3;

  /// "" when valid, else the reason.
  std::string validate() const;
};

/// Why an observation has (or has no) true pixel.
enum class TruePixelStatus {
  kOk,
  kNoLandmark,       ///< feature id not in dataset.landmarks
  kNoGroundTruth,    ///< t_cam + td outside the ground truth
  kProjectionFailed  ///< behind the camera (or non-finite)
};

/// The true pixel of every observation, in the dataset's order:
/// uv_px[i][j] / status[i][j] belong to dataset.frames[i].features[j]
/// (uv_px is NaN where status is not kOk).
struct TruePixels {
  std::vector<std::vector<Eigen::Vector2d>> uv_px;
  std::vector<std::vector<TruePixelStatus>> status;
  int64_t observations = 0;
  int64_t ok = 0, no_landmark = 0, no_groundtruth = 0, projection_failed = 0;
};

/// True pixels of every observation of `dataset` (read with features and landmarks) under the
/// true calibration `truth` (T_C_I, td_s; its intrinsics are not used) and `intrinsics`.
/// Throws InputError, naming the dataset's file, when the dataset has no feature
/// observations, no landmarks (landmarks.csv) or no ground truth; when the intrinsics or the
/// options are invalid; or when T_C_I is not finite.
TruePixels ComputeTruePixels(const Dataset& dataset, const CameraImuCalibration& truth,
                             const CameraIntrinsics& intrinsics,
                             const FeatureTruthOptions& options = {});

/// Statistics of (recorded uv - true uv) over the observations with a true pixel.
struct FeatureModelCheck {
  int64_t observations = 0;  ///< all observations in the dataset
  int64_t count = 0;         ///< compared (had a true pixel)
  int64_t no_landmark = 0, no_groundtruth = 0, projection_failed = 0;
  Eigen::Vector2d mean_px = Eigen::Vector2d::Zero();  ///< per axis (u, v)
  Eigen::Vector2d std_px = Eigen::Vector2d::Zero();   ///< per axis, population std
  double rms_px = 0;  ///< sqrt(mean(|d|^2)) over both axes together, per observation
  double max_px = 0;  ///< largest |d| (norm of the 2-vector)

  /// Two lines: count, mean, std, RMS, max; what could not be compared.
  std::string Summary() const;
};

FeatureModelCheck CheckFeatureModel(const Dataset& dataset, const TruePixels& truth);
/// Same, computing the true pixels first (ComputeTruePixels's errors).
FeatureModelCheck CheckFeatureModel(const Dataset& dataset, const CameraImuCalibration& truth,
                                    const CameraIntrinsics& intrinsics,
                                    const FeatureTruthOptions& options = {});

/// What RenoiseFeatures did.
struct RenoiseCounts {
  int64_t renoised = 0;
  /// Kept as recorded (no true pixel), by reason.
  int64_t no_landmark = 0, no_groundtruth = 0, projection_failed = 0;
  int64_t kept() const { return no_landmark + no_groundtruth + projection_failed; }
};

/// A copy of `dataset` in which every observation with a true pixel is replaced by
/// true uv + sigma_px * N(0, 1) per axis (tdvio::sim::SimRng(seed, kPixelNoise), drawn in
/// the order of frames and features, u then v, for the re-noised observations only); the
/// others are kept as recorded and counted. Ids, order, frame stamps and everything else
/// are unchanged. Throws InputError when sigma_px is negative or not finite, or when `truth`
/// was not computed for this dataset (other frame or feature counts).
Dataset RenoiseFeatures(const Dataset& dataset, const TruePixels& truth, double sigma_px,
                        uint64_t seed, RenoiseCounts* counts = nullptr);
/// Same, computing the true pixels first (ComputeTruePixels's errors).
Dataset RenoiseFeatures(const Dataset& dataset, const CameraImuCalibration& truth,
                        const CameraIntrinsics& intrinsics, double sigma_px, uint64_t seed,
                        const FeatureTruthOptions& options = {}, RenoiseCounts* counts = nullptr);

}  // namespace eval
}  // namespace tdvio

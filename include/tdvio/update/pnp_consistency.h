// Outlier rejection that does not depend on the filter's prior: the observations of one
// frame of known landmarks over-determine the camera pose, so a gross outlier disagrees with
// the pose that RANSAC-PnP fits to the others. The chi-square gate of the EKF update cannot
// reject it while the predicted pixel covariance is still dominated by wide priors (the first
// update: extrinsics 5 deg, td 30 ms give a predicted sigma of ~40 px, so a 50 px outlier
// passes and corrupts the state; tests/pipeline/bad_input_test.cpp). Used by the map mode
// while the gate is wide. Derivation: docs/math/map_update.md ("Gross outliers while the gate
// is wide").
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace tdvio {

struct PnpConsistencyOptions {
  /// Pixel noise sigma [px] of the observations.
  double pixel_sigma_px = 1.0;
  /// An observation is an outlier when its reprojection error under the pose fitted to the
  /// RANSAC inliers is outside this quantile of its predicted (noise + pose) covariance.
  double probability = 0.999;
  /// Fewer observations than this: no check (all kept).
  int min_observations = 6;
  /// RANSAC: confidence and iteration cap.
  double confidence = 0.999;
  int max_iterations = 200;
  /// No decision when fewer than this fraction are inliers (all kept: the frame is not
  /// explained by one pose, e.g. wrong landmark ids, and the gate decides).
  double min_inlier_fraction = 0.5;

  /// "" when valid, else the reason.
  std::string validate() const;
};

struct PnpConsistencyResult {
  bool checked = false;        ///< a pose was found and the inlier test applied
  std::vector<bool> inlier;    ///< per observation (all true when !checked)
  int outliers = 0;
};

/// True when the points lie on a plane (smallest singular value of the centred points
/// below 1e-6 of the largest): PnP then by IPPE.
bool IsPlanar(const std::vector<Eigen::Vector3d>& points);

/// p_M: landmark positions in the map frame; xn: their undistorted normalised image
/// coordinates (same order); focal_px converts pixel_sigma_px to normalised units.
PnpConsistencyResult CheckPnpConsistency(const std::vector<Eigen::Vector3d>& p_M,
                                         const std::vector<Eigen::Vector2d>& xn,
                                         double focal_px, const PnpConsistencyOptions& options);

}  // namespace tdvio

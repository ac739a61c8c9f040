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

#include "tdvio/update/update_options.h"

namespace tdvio {

struct PnpConsistencyResult {
  bool checked = false;        ///< a pose was found and the inlier test applied
  std::vector<bool> inlier;    ///< per observation (all true when !checked)
  int outliers = 0;
};

/// True when the points lie on a plane (smallest singular value of the centred points
/// below 1e-6 of the largest): PnP then by IPPE.
bool IsPlanar(const std::vector<Eigen::Vector3d>& points);

/// p_M: landmark positions in the map frame; xn: their undistorted normalised image
/// coordinates (same order); pixel_sigma_px: the observations' noise per coordinate, which
/// focal_px converts to normalised units. Throws InputError on a size mismatch or invalid
/// options.
PnpConsistencyResult CheckPnpConsistency(const std::vector<Eigen::Vector3d>& p_M,
                                         const std::vector<Eigen::Vector2d>& xn,
                                         double focal_px, double pixel_sigma_px,
                                         const PnpConsistencyOptions& options);

}  // namespace tdvio

// Triangulation of one point feature from bearing observations in several camera poses,
// as needed by the MSCKF updater (Li & Mourikis 2014, sec. 5.2: the feature position is
// estimated from the clone window before the null-space projection). Math: docs/math/msckf.md,
// section "Triangulation".
//
//  1. Linear init: the point minimising the sum of squared distances to the rays
//     (midpoint method), solved in the anchor camera frame A (the first observation).
//  2. Levenberg-Marquardt on the inverse-depth parameters (alpha, beta, rho) of the point in A,
//     p_A = [alpha, beta, 1] / rho, minimising the normalised-image reprojection errors.
//  3. Checks, each with its own reason: too few views, too little parallax, behind a camera,
//     not converged, large reprojection error.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/update/update_counters.h"  // TriangulationStatus
#include "tdvio/update/update_options.h"

namespace tdvio {


struct TriangulationResult {
  TriangulationStatus status = TriangulationStatus::kTooFewObservations;
  std::string message;                       ///< detail on failure ("" on success).
  Eigen::Vector3d p_G_f = Eigen::Vector3d::Zero();  ///< point in G (valid when kOk).
  int anchor_index = 0;                      ///< index of the anchor view A.
  Eigen::Vector3d inverse_depth_A = Eigen::Vector3d::Zero();  ///< (alpha, beta, rho) in A.
  double parallax_rad = 0.0;                 ///< largest angle between two rays at the point.
  double max_reprojection_error = 0.0;       ///< normalised image units, over all views.
  double rms_reprojection_error = 0.0;
  int iterations = 0;

  bool ok() const { return status == TriangulationStatus::kOk; }
};

/// Triangulates a feature seen at undistorted normalised coordinates xn[k] (x/z, y/z in C_k)
/// from camera poses T_G_C[k] (maps C_k -> G). The first view is the anchor. Never throws;
/// the reason of a failure is in the result.
TriangulationResult TriangulatePoint(const std::vector<Eigen::Isometry3d>& T_G_C,
                                     const std::vector<Eigen::Vector2d>& xn,
                                     const TriangulationOptions& options = {});

}  // namespace tdvio

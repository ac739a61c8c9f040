// The rotation between two views of the same scene from feature bearings, for the tracks
// source curve of TD-ICP (issue #14; Kelly & Sukhatme 2010, sec. 4.2.2 with a camera that
// sees no known target). Derivation: docs/math/tdicp.md ("Tracks source curve").
//
// Two estimates, chosen by the parallax the rotation leaves unexplained:
//  - rotation only (Kabsch / Horn on the bearings): exact under pure rotation, biased by
//    the flow of the translation otherwise (v dt / depth);
//  - the essential matrix (OpenCV, 5-point RANSAC, recoverPose) refined by Ceres over the
//    inliers' epipolar angles with the translation direction free on the unit sphere,
//    unbiased under translation but ill-conditioned without it.
// Bearings are unit vectors in each camera's frame: f1 in C1, f2 in C2, of the same point.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/tdicp_calibration.h"

namespace tdvio {

/// R minimising sum_j |a_j - R b_j|^2 (a proper rotation; the SVD solution of Kabsch).
Eigen::Matrix3d FitRotationOnly(const std::vector<Eigen::Vector3d>& a,
                                const std::vector<Eigen::Vector3d>& b);

/// The epipolar angle of one pair: the sine of the angle of f2 from the epipolar plane
/// spanned by t and R f1 in C2 (x2 = R x1 + t, R = R_C2_C1). Zero for an exact pair.
double EpipolarAngle(const Eigen::Matrix3d& R_C2_C1, const Eigen::Vector3d& t_C2,
                     const Eigen::Vector3d& f1, const Eigen::Vector3d& f2);

struct TwoViewRotation {
  bool ok = false;
  bool essential = false;     ///< from the essential matrix (else rotation only)
  Eigen::Quaterniond q_C1_C2 = Eigen::Quaterniond::Identity();  ///< R_C1_C2
  /// Covariance of R_C1_C2's right perturbation, R_C1_C2 Exp(delta) [rad^2].
  Eigen::Matrix3d cov_rad2 = Eigen::Matrix3d::Identity();
  int pairs = 0, inliers = 0;
  double parallax_px = 0;     ///< median distance of the pairs after the rotation-only fit
  std::string why;            ///< when !ok
};

/// f1[j] and f2[j] are the unit bearings of one point in C1 and C2; focal_px converts the
/// options' pixel thresholds and sigmas to angles.
TwoViewRotation EstimateTwoViewRotation(const std::vector<Eigen::Vector3d>& f1,
                                        const std::vector<Eigen::Vector3d>& f2, double focal_px,
                                        const TdIcpTracksOptions& options);

}  // namespace tdvio

// Linearity of an MSCKF track's feature (docs/math/msckf.md, "Low-parallax tracks"): the
// null-space projection removes the triangulated feature's error dp_f only to first order.
// Two remedies for low-parallax features, shared by every mode that runs MSCKF tracks
// (MsckfUpdater::BuildStacked):
//  - a test: the feature's pixel-noise sigma over its distance (FeatureRelativeSigma), the
//    same measure as the SLAM landmarks' initialisation conditioning (docs/math/slam.md);
//  - an inflation of the track's R by the covariance of the second-order rest
//    1/2 dp_f^T (d^2 uv_i / dp_f^2) dp_f (SecondOrderRestCovariance), applied by whitening
//    the track before the projection (WhitenBySecondOrderRest).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "camera/camera_model.h"
#include "state/state.h"
#include "update/msckf_linearization.h"

namespace tdvio {

/// Largest axis of the feature's pixel-noise covariance sigma_px^2 (H_f_gram)^-1 over its
/// distance to the camera of the newest clone of `system` (current clone and extrinsics).
/// Infinite if H_f_gram is singular or a clone is missing.
double FeatureRelativeSigma(const State& state, const MsckfFeatureSystem& system,
                            double sigma_px);

/// Second derivatives of the pixel uv = camera(p_C) wrt p_C: (*d2uv_dpc2)[j] is the 3x3
/// Hessian of uv(j), by central differences of the camera's analytic Jacobian (step
/// 1e-4 of the depth; any distortion model). False if p_C or a step point is not in front
/// of the camera (min_depth_m).
bool PixelHessianWrtCameraPoint(const CameraModel& camera, const Eigen::Vector3d& p_C,
                                std::vector<Eigen::Matrix3d>* d2uv_dpc2,
                                double min_depth_m = 1e-3);

/// Covariance (second moment) of the rows s_i = 1/2 dp^T A_i dp for dp ~ N(0, P):
/// E[s_i s_j] = 1/4 (tr(A_i P) tr(A_j P) + 2 tr(A_i P A_j P)) (Isserlis), including the
/// mean 1/2 tr(A_i P), which no projection removes. A: one symmetric 3x3 per row.
Eigen::MatrixXd SecondOrderRestCovariance(const std::vector<Eigen::Matrix3d>& A,
                                          const Eigen::Matrix3d& P);

/// Hessians of the track's predicted pixels wrt p_G_f (at the current clones and
/// extrinsics: R_C_G^T A_C R_C_G per coordinate), in the rows' order of `system`.
bool FeaturePixelHessians(const State& state, const CameraModel& camera,
                          const MsckfFeatureSystem& system,
                          std::vector<Eigen::Matrix3d>* d2uv_dpf2, double min_depth_m = 1e-3);

/// Whitens the track's rows (H_x, H_f, r) by sigma_px (sigma_px^2 I + scale S)^-1/2, S the
/// SecondOrderRestCovariance of its feature at P_f = sigma_px^2 H_f_gram^-1: afterwards
/// the rows have the isotropic noise sigma_px^2 I the updater assumes. False (system
/// unchanged) if the Hessians or the Cholesky factor fail.
bool WhitenBySecondOrderRest(const State& state, const CameraModel& camera, double sigma_px,
                             double scale, MsckfFeatureSystem* system,
                             double min_depth_m = 1e-3);

}  // namespace tdvio

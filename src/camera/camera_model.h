// Camera projection for pinhole + {none, radtan, equidistant} distortion, in Kalibr's
// conventions (pixel centres at integer coordinates). Derivation: docs/math/camera.md.
//
// Chain: p_C (3D, camera frame) -> xn = (x/z, y/z) normalised undistorted
//        -> xd = distort(xn) -> uv_px = (fu * xd.x + cu, fv * xd.y + cv).
#pragma once

#include <Eigen/Core>

#include "tdvio/core/calibration.h"

namespace tdvio {

class CameraModel {
 public:
  /// Throws InputError when intrinsics.validate() is not "".
  explicit CameraModel(const CameraIntrinsics& intrinsics);

  const CameraIntrinsics& intrinsics() const { return intr_; }

  /// Normalised undistorted -> distorted pixel. Optional Jacobian d uv / d xn.
  Eigen::Vector2d DistortAndProject(const Eigen::Vector2d& xn,
                                    Eigen::Matrix2d* duv_dxn = nullptr) const;

  /// Distortion only, in normalised coordinates: xn -> xd. Optional d xd / d xn.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* dxd_dxn = nullptr) const;

  /// Distorted pixel -> normalised undistorted (iterative inverse). False if it fails to
  /// converge or the pixel is not finite. radtan: Newton/Gauss-Newton on Distort(xn) = xd
  /// from xn = xd; equidistant: 1-D Newton on theta_d(theta). The result reproduces the
  /// pixel to < 1e-9 in normalised units (~1e-6 px) or false is returned.
  bool Undistort(const Eigen::Vector2d& uv_px, Eigen::Vector2d* xn) const;

  /// Same as Undistort, from distorted normalised coordinates xd = K^-1 uv.
  bool UndistortNormalized(const Eigen::Vector2d& xd, Eigen::Vector2d* xn) const;

  static constexpr int kMaxUndistortIterations = 50;

  /// Point in C -> distorted pixel. False if the point is not in front of the camera
  /// (z <= min_depth_m). Optional Jacobian d uv / d p_C.
  bool Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv_px,
               Eigen::Matrix<double, 2, 3>* duv_dpc = nullptr, double min_depth_m = 1e-3) const;

  /// True if the pixel lies in the image (with a border margin).
  bool InImage(const Eigen::Vector2d& uv_px, double border_px = 0.0) const;

 private:
  CameraIntrinsics intr_;
};

}  // namespace tdvio

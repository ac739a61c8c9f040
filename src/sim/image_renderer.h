// Rendered grayscale images of a scene of textured planar rectangles, seen by a camera with
// the intrinsics and distortion of tdvio::CameraModel. Method (docs/math/simulator.md,
// "Rendered images"):
//   1. every plane's texture is warped with cv::warpPerspective into an undistorted pinhole
//      image, `supersample` times finer than the output and wide enough to hold the whole
//      distorted field of view; the plane is clipped against a near plane in 3D first, so
//      only the part in front of the camera is drawn (planes drawn far to near);
//   2. distortion by cv::remap with a map built once from CameraModel: each distorted
//      output (sub)pixel is undistorted to find its pinhole (sub)pixel;
//   3. box-filter down to the output size (cv::INTER_AREA), optional Gaussian blur,
//      seeded Gaussian noise in gray levels, rounding to 8 bits.
// Pixel convention: centres at integer coordinates (OpenCV, Kalibr, CameraModel).
// A texture's pixel (a, b) (a column, b row) is the point
//   x_P = (a + 0.5) / px_per_m,  y_P = size_y_m - (b + 0.5) / px_per_m,  z_P = 0
// of the plane frame P, i.e. row 0 at the top (y_P = size_y_m) and the plane's front (the
// side it is seen from) is +z_P.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "tdvio/core/calibration.h"
#include "camera/camera_model.h"

namespace tdvio {
namespace sim {

struct ImageRenderOptions {
  /// Output pixels are the mean of supersample^2 samples (1 = no supersampling).
  int supersample = 2;
  /// Sigma of the white Gaussian noise added to each pixel [gray levels, 0..255].
  double noise_sigma_gray = 2.0;
  /// Sigma of a Gaussian blur of the output image [px]; 0 = none.
  double blur_sigma_px = 0.0;
  /// Gray level where no plane is seen.
  double background_gray = 100.0;
  /// Planes are clipped at this depth in front of the camera [m].
  double near_clip_m = 0.02;

  /// "" when valid, else the reason (names the field).
  std::string validate() const;
};

/// A textured rectangle [0, size_m.x] x [0, size_m.y] in the z = 0 plane of frame P.
struct TexturedPlane {
  Eigen::Isometry3d T_G_P = Eigen::Isometry3d::Identity();
  Eigen::Vector2d size_m = Eigen::Vector2d::Zero();
  double px_per_m = 0.0;  ///< texture resolution
  cv::Mat texture;        ///< CV_8UC1, (round(size_y * px_per_m)) x (round(size_x * px_per_m))
};

class ImageRenderer {
 public:
  /// Builds the distortion map (one CameraModel::Undistort per output sample). Throws
  /// InputError for invalid intrinsics or options.
  ImageRenderer(const CameraIntrinsics& intrinsics, const ImageRenderOptions& options = {});

  /// Adds a plane (its texture pyramid is built here). Throws InputError for an empty or
  /// non-CV_8UC1 texture, a non-positive size or resolution.
  void AddPlane(const TexturedPlane& plane);

  /// Renders the scene seen from camera pose T_G_C (camera -> world). Noise is drawn from
  /// a generator seeded by noise_seed only: same pose and seed, same image.
  cv::Mat Render(const Eigen::Isometry3d& T_G_C, uint64_t noise_seed) const;

  /// Motion blur: the mean of the noiseless images at the given poses (e.g. sampled over
  /// the exposure), then blur and noise as Render. One pose: the same image as Render.
  /// Throws InputError for an empty list.
  cv::Mat RenderExposure(const std::vector<Eigen::Isometry3d>& T_G_C, uint64_t noise_seed) const;

  /// The undistorted, supersampled pinhole image of step 1 (float, gray levels) and its
  /// camera matrix (for tests and debugging).
  cv::Mat RenderPinhole(const Eigen::Isometry3d& T_G_C) const;
  const Eigen::Matrix3d& pinhole_K() const { return K_pinhole_; }

  const CameraModel& camera() const { return camera_; }
  const ImageRenderOptions& options() const { return options_; }
  size_t num_planes() const { return planes_.size(); }

 private:
  struct PlaneData {
    TexturedPlane plane;
    std::vector<cv::Mat> pyramid;  ///< CV_32F, level 0 = texture
  };
  void DrawPlane(const PlaneData& p, const Eigen::Isometry3d& T_C_G, cv::Mat* canvas) const;
  /// Steps 1-3 without blur and noise: CV_32F at the output size.
  cv::Mat RenderFloat(const Eigen::Isometry3d& T_G_C) const;
  /// Blur, noise, rounding.
  cv::Mat Finish(cv::Mat image, uint64_t noise_seed) const;

  CameraModel camera_;
  ImageRenderOptions options_;
  Eigen::Matrix3d K_pinhole_ = Eigen::Matrix3d::Identity();
  cv::Size pinhole_size_;
  cv::Mat map_x_, map_y_;  ///< supersampled distorted sample -> pinhole pixel (CV_32F)
  std::vector<PlaneData> planes_;
};

}  // namespace sim
}  // namespace tdvio

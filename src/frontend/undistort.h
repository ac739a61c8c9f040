// Undistortion of pixels (through tdvio::CameraModel) and of whole images (OpenCV maps),
// for Kalibr's pinhole models: radtan = OpenCV's (k1 k2 p1 p2), equidistant = OpenCV's
// fisheye (k1..k4). Pixel centres at integers (Kalibr = OpenCV). docs/math/frontend.md.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "tdvio/core/calibration.h"
#include "camera/camera_model.h"

namespace tdvio {

/// Raw (distorted) pixels -> normalised undistorted coordinates. ok (if given) is set per
/// point; a failed point gets NaN coordinates.
std::vector<Eigen::Vector2d> UndistortPixels(const CameraModel& camera,
                                             const std::vector<Eigen::Vector2d>& uv_px,
                                             std::vector<bool>* ok = nullptr);

/// Pinhole camera matrix [fu 0 cu; 0 fv cv; 0 0 1] of the intrinsics.
cv::Matx33d CameraMatrix(const CameraIntrinsics& intrinsics);

/// Remap tables from an undistorted pinhole image (camera matrix K_new, size out_size) to
/// the raw image: out(u, v) = raw(map_x(u, v), map_y(u, v)).
struct UndistortMaps {
  cv::Mat map_x, map_y;  ///< CV_32FC1, raw pixel coordinates (OpenCV convention)
  cv::Matx33d K_new;
  cv::Size size;
};

/// Builds the maps with cv::initUndistortRectifyMap (none/radtan) or
/// cv::fisheye::initUndistortRectifyMap (equidistant). An empty out_size means the raw
/// image size; K_new defaults to the raw camera matrix. Throws InputError when the
/// intrinsics are invalid.
UndistortMaps MakeUndistortMaps(const CameraIntrinsics& intrinsics,
                                const cv::Matx33d* K_new = nullptr,
                                cv::Size out_size = cv::Size());

/// Undistorts a whole image (bilinear; black outside the raw image). Throws InputError for
/// an empty image or maps.
cv::Mat UndistortImage(const cv::Mat& raw, const UndistortMaps& maps);

}  // namespace tdvio

#include "frontend/undistort.h"

#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "tdvio/core/error.h"

namespace tdvio {

std::vector<Eigen::Vector2d> UndistortPixels(const CameraModel& camera,
                                             const std::vector<Eigen::Vector2d>& uv_px,
                                             std::vector<bool>* ok) {
  std::vector<Eigen::Vector2d> out(uv_px.size());
  if (ok) ok->assign(uv_px.size(), false);
  for (size_t i = 0; i < uv_px.size(); ++i) {
    Eigen::Vector2d xn;
    if (camera.Undistort(uv_px[i], &xn)) {
      out[i] = xn;
      if (ok) (*ok)[i] = true;
    } else {
      out[i].setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return out;
}

cv::Matx33d CameraMatrix(const CameraIntrinsics& in) {
  return cv::Matx33d(in.fu_px, 0, in.cu_px, 0, in.fv_px, in.cv_px, 0, 0, 1);
}

UndistortMaps MakeUndistortMaps(const CameraIntrinsics& in, const cv::Matx33d* K_new,
                                cv::Size out_size) {
  const std::string why = in.validate();
  if (!why.empty()) throw InputError("MakeUndistortMaps: intrinsics: " + why);
  UndistortMaps maps;
  maps.K_new = K_new ? *K_new : CameraMatrix(in);
  maps.size = out_size.area() > 0 ? out_size : cv::Size(in.width_px, in.height_px);
  const cv::Matx33d K = CameraMatrix(in);
  const cv::Vec4d d(in.distortion_coeffs[0], in.distortion_coeffs[1], in.distortion_coeffs[2],
                    in.distortion_coeffs[3]);
  if (in.distortion == DistortionModel::kEquidistant) {
    cv::fisheye::initUndistortRectifyMap(K, d, cv::Matx33d::eye(), maps.K_new, maps.size,
                                         CV_32FC1, maps.map_x, maps.map_y);
  } else {
    const cv::Vec4d dd = in.distortion == DistortionModel::kRadtan ? d : cv::Vec4d(0, 0, 0, 0);
    cv::initUndistortRectifyMap(K, dd, cv::Matx33d::eye(), maps.K_new, maps.size, CV_32FC1,
                                maps.map_x, maps.map_y);
  }
  return maps;
}

cv::Mat UndistortImage(const cv::Mat& raw, const UndistortMaps& maps) {
  if (raw.empty()) throw InputError("UndistortImage: empty image");
  if (maps.map_x.empty()) throw InputError("UndistortImage: maps not built");
  cv::Mat out;
  cv::remap(raw, out, maps.map_x, maps.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

}  // namespace tdvio

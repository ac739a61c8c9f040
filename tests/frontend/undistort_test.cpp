// Undistortion helpers: pixels through CameraModel, and image maps (OpenCV) that must agree
// with CameraModel's distortion for radtan and equidistant.
#include "frontend/undistort.h"

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "sim/sim_config.h"

namespace tdvio {
namespace {

CameraIntrinsics Equidistant() {
  CameraIntrinsics in = sim::CameraSimConfig::EurocIntrinsics();
  in.distortion = DistortionModel::kEquidistant;
  in.distortion_coeffs << -0.01, 0.02, -0.005, 0.001;
  return in;
}

// map(u, v) must be the raw pixel that CameraModel projects the ray of K_new^-1 (u, v) to.
void CheckMapsAgreeWithModel(const CameraIntrinsics& in) {
  const CameraModel cam(in);
  const cv::Matx33d K_new(400, 0, 370, 0, 400, 245, 0, 0, 1);
  const UndistortMaps maps = MakeUndistortMaps(in, &K_new);
  ASSERT_EQ(maps.map_x.size(), cv::Size(752, 480));
  double worst = 0;
  for (int v = 20; v < 460; v += 37) {
    for (int u = 20; u < 730; u += 41) {
      const Eigen::Vector2d xn((u - K_new(0, 2)) / K_new(0, 0), (v - K_new(1, 2)) / K_new(1, 1));
      const Eigen::Vector2d uv = cam.DistortAndProject(xn);
      const Eigen::Vector2d m(maps.map_x.at<float>(v, u), maps.map_y.at<float>(v, u));
      worst = std::max(worst, (uv - m).norm());
    }
  }
  EXPECT_LT(worst, 1e-3) << DistortionModelName(in.distortion);
}

TEST(Undistort, RadtanMapsAgreeWithCameraModel) {
  CheckMapsAgreeWithModel(sim::CameraSimConfig::EurocIntrinsics());
}
TEST(Undistort, EquidistantMapsAgreeWithCameraModel) { CheckMapsAgreeWithModel(Equidistant()); }

TEST(Undistort, PixelsRoundTripThroughCameraModel) {
  for (const CameraIntrinsics& in : {sim::CameraSimConfig::EurocIntrinsics(), Equidistant()}) {
    const CameraModel cam(in);
    std::vector<Eigen::Vector2d> uv;
    for (int v = 10; v < 480; v += 47)
      for (int u = 10; u < 752; u += 53) uv.emplace_back(u + 0.25, v - 0.4);
    std::vector<bool> ok;
    const auto xn = UndistortPixels(cam, uv, &ok);
    ASSERT_EQ(xn.size(), uv.size());
    for (size_t i = 0; i < uv.size(); ++i) {
      ASSERT_TRUE(ok[i]);
      EXPECT_LT((cam.DistortAndProject(xn[i]) - uv[i]).norm(), 1e-6);
    }
  }
  std::vector<bool> ok;
  const auto bad = UndistortPixels(CameraModel(sim::CameraSimConfig::EurocIntrinsics()),
                                   {Eigen::Vector2d(std::nan(""), 0.0)}, &ok);
  EXPECT_FALSE(ok[0]);
  EXPECT_TRUE(std::isnan(bad[0].x()));
}

// A raw image of a straight line (drawn through the distortion) becomes straight.
TEST(Undistort, ImageOfAStraightLineIsStraightAfterUndistortion) {
  const CameraIntrinsics in = sim::CameraSimConfig::EurocIntrinsics();
  const CameraModel cam(in);
  cv::Mat raw(480, 752, CV_8UC1, cv::Scalar(0));
  for (double s = -0.6; s <= 0.6; s += 0.0005) {
    const Eigen::Vector2d uv = cam.DistortAndProject(Eigen::Vector2d(s, 0.35));
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u >= 0 && v >= 0 && u < 752 && v < 480) raw.at<uint8_t>(v, u) = 255;
  }
  const UndistortMaps maps = MakeUndistortMaps(in);
  const cv::Mat und = UndistortImage(raw, maps);
  // Expected row: v = fv * 0.35 + cv.
  const double v_expected = in.fv_px * 0.35 + in.cv_px;
  int cols = 0;
  for (int u = 150; u < 600; u += 10) {
    double sum = 0, wsum = 0;
    for (int v = 0; v < 480; ++v) {
      sum += v * und.at<uint8_t>(v, u);
      wsum += und.at<uint8_t>(v, u);
    }
    if (wsum <= 0) continue;
    ++cols;
    EXPECT_NEAR(sum / wsum, v_expected, 1.0) << "column " << u;
  }
  EXPECT_GE(cols, 40);
  EXPECT_THROW(UndistortImage(cv::Mat(), maps), InputError);
  CameraIntrinsics bad = in;
  bad.fu_px = -1;
  EXPECT_THROW(MakeUndistortMaps(bad), InputError);
}

}  // namespace
}  // namespace tdvio

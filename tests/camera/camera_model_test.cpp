// Tests of tdvio::CameraModel: Jacobians vs central differences, Undistort o Distort over
// the whole image, agreement with OpenCV (cv::projectPoints / cv::fisheye::projectPoints).
#include "camera/camera_model.h"

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "tdvio/core/error.h"
#include "sim/sim_config.h"
#include "test_support/numeric_diff.h"
#include "test_support/shared_data.h"
#include "test_support/test_rng.h"

namespace tdvio {
namespace {

// A wide-angle equidistant camera (coefficients of the size Kalibr reports for fisheyes).
CameraIntrinsics Equidistant() {
  CameraIntrinsics c;
  c.fu_px = 190.97;
  c.fv_px = 190.97;
  c.cu_px = 254.93;
  c.cv_px = 256.90;
  c.distortion = DistortionModel::kEquidistant;
  c.distortion_coeffs << 0.0034823894, 0.000715034, -0.0020532361, 0.0002029367;
  c.width_px = 512;
  c.height_px = 512;
  return c;
}

CameraIntrinsics Pinhole() {
  CameraIntrinsics c = sim::CameraSimConfig::EurocIntrinsics();
  c.distortion = DistortionModel::kNone;
  c.distortion_coeffs.setZero();
  return c;
}

std::vector<CameraIntrinsics> AllModels() {
  return {Pinhole(), sim::CameraSimConfig::EurocIntrinsics(), Equidistant()};
}

// Normalised points over the field of view of each camera (inside the image).
std::vector<Eigen::Vector2d> SampleNormalisedPoints(const CameraModel& cam) {
  std::vector<Eigen::Vector2d> pts;
  const auto& c = cam.intrinsics();
  for (int v = 0; v < c.height_px; v += 37) {
    for (int u = 0; u < c.width_px; u += 41) {
      Eigen::Vector2d xn;
      if (cam.Undistort(Eigen::Vector2d(u, v), &xn)) pts.push_back(xn);
    }
  }
  pts.push_back(Eigen::Vector2d::Zero());
  pts.push_back(Eigen::Vector2d(1e-12, -1e-12));
  return pts;
}

TEST(CameraModel, RejectsInvalidIntrinsics) {
  CameraIntrinsics c = sim::CameraSimConfig::EurocIntrinsics();
  c.fu_px = -1.0;
  EXPECT_THROW(CameraModel cam(c), InputError);
  c = sim::CameraSimConfig::EurocIntrinsics();
  c.width_px = 0;
  EXPECT_THROW(CameraModel cam(c), InputError);
}

TEST(CameraModel, DuvDxnMatchesCentralDifferences) {
  for (const auto& intr : AllModels()) {
    const CameraModel cam(intr);
    const auto pts = SampleNormalisedPoints(cam);
    ASSERT_GT(pts.size(), 50u) << DistortionModelName(intr.distortion);
    const double h = 1e-6;
    for (const auto& xn : pts) {
      Eigen::Matrix2d J;
      cam.DistortAndProject(xn, &J);
      const Eigen::Matrix2d num = testing::NumericJacobian(
          [&](const Eigen::Vector2d& x) { return cam.DistortAndProject(x); }, xn, h);
      // J entries are ~f (hundreds of px per unit): relative 1e-7.
      EXPECT_LT((J - num).norm(), 1e-7 * intr.fu_px)
          << DistortionModelName(intr.distortion) << " xn=" << xn.transpose() << ": "
          << testing::CompareJacobians(J, num);
    }
  }
}

TEST(CameraModel, DuvDpcMatchesCentralDifferences) {
  sim::SimRng rng = testing::TestRng(31);
  for (const auto& intr : AllModels()) {
    const CameraModel cam(intr);
    const auto pts = SampleNormalisedPoints(cam);
    for (size_t k = 0; k < pts.size(); k += 3) {
      const double z = rng.Uniform(0.3, 10.0);
      const Eigen::Vector3d p(pts[k].x() * z, pts[k].y() * z, z);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.Project(p, &uv, &J));
      auto project = [&](const Eigen::Vector3d& x) {
        Eigen::Vector2d u;
        EXPECT_TRUE(cam.Project(x, &u)) << x.transpose();
        return u;
      };
      const Eigen::Matrix<double, 2, 3> num = testing::NumericJacobian(project, p, 1e-6 * z);
      EXPECT_LT((J - num).norm(), 1e-6 * intr.fu_px / z)
          << DistortionModelName(intr.distortion) << " p=" << p.transpose() << ": "
          << testing::CompareJacobians(J, num);
    }
  }
}

TEST(CameraModel, UndistortDistortRoundTripOverWholeImage) {
  for (const auto& intr : AllModels()) {
    const CameraModel cam(intr);
    double max_err_px = 0.0;
    int n = 0;
    // Every 2nd pixel in both directions, plus the exact corners and edges.
    for (int v = 0; v <= intr.height_px; v += 2) {
      for (int u = 0; u <= intr.width_px; u += 2) {
        const Eigen::Vector2d uv(std::min(u, intr.width_px - 1) + (u == intr.width_px ? 0.49 : 0.0) - (u == 0 ? 0.5 : 0.0),
                                 std::min(v, intr.height_px - 1) + (v == intr.height_px ? 0.49 : 0.0) - (v == 0 ? 0.5 : 0.0));
        Eigen::Vector2d xn;
        const Eigen::Vector2d xd((uv.x() - intr.cu_px) / intr.fu_px, (uv.y() - intr.cv_px) / intr.fv_px);
        if (intr.distortion == DistortionModel::kEquidistant && xd.norm() > 1.5) {
          // This fisheye sees beyond 90 deg in its corners (theta_d ~ 1.9 rad): no point
          // of the normalised plane maps there, so Undistort must refuse.
          if (xd.norm() > 1.6) {
            EXPECT_FALSE(cam.Undistort(uv, &xn)) << uv.transpose();
          }
          continue;
        }
        ASSERT_TRUE(cam.Undistort(uv, &xn))
            << DistortionModelName(intr.distortion) << " failed at " << uv.transpose();
        max_err_px = std::max(max_err_px, (cam.DistortAndProject(xn) - uv).norm());
        ++n;
      }
    }
    EXPECT_LT(max_err_px, 1e-6) << DistortionModelName(intr.distortion) << " over " << n;
  }
}

TEST(CameraModel, DistortUndistortRecoversNormalisedPoint) {
  for (const auto& intr : AllModels()) {
    const CameraModel cam(intr);
    for (const auto& xn : SampleNormalisedPoints(cam)) {
      Eigen::Vector2d back;
      ASSERT_TRUE(cam.Undistort(cam.DistortAndProject(xn), &back));
      EXPECT_LT((back - xn).norm(), 1e-9 * (1.0 + xn.norm())) << DistortionModelName(intr.distortion);
    }
  }
}

TEST(CameraModel, UndistortFailsCleanly) {
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  Eigen::Vector2d xn;
  EXPECT_FALSE(cam.Undistort(Eigen::Vector2d(NAN, 10.0), &xn));
  EXPECT_FALSE(cam.Undistort(Eigen::Vector2d(INFINITY, 10.0), &xn));
  // Far outside the image, the radtan polynomial has no inverse near the start point: it
  // must return false or a point that really reproduces the pixel, never garbage.
  const Eigen::Vector2d far(1e5, -1e5);
  if (cam.Undistort(far, &xn)) {
    EXPECT_LT((cam.DistortAndProject(xn) - far).norm(), 1e-3);
  }
}

TEST(CameraModel, AgreesWithOpenCvRadtan) {
  for (const auto& intr : {sim::CameraSimConfig::EurocIntrinsics(), Pinhole()}) {
    const CameraModel cam(intr);
    std::vector<cv::Point3d> obj;
    std::vector<Eigen::Vector2d> ours;
    for (const auto& xn : SampleNormalisedPoints(cam)) {
      const double z = 2.5;
      const Eigen::Vector3d p(xn.x() * z, xn.y() * z, z);
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.Project(p, &uv));
      obj.emplace_back(p.x(), p.y(), p.z());
      ours.push_back(uv);
    }
    const cv::Matx33d K(intr.fu_px, 0, intr.cu_px, 0, intr.fv_px, intr.cv_px, 0, 0, 1);
    const cv::Vec4d D(intr.distortion_coeffs(0), intr.distortion_coeffs(1),
                      intr.distortion_coeffs(2), intr.distortion_coeffs(3));
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, img);
    ASSERT_EQ(img.size(), ours.size());
    for (size_t i = 0; i < img.size(); ++i) {
      EXPECT_NEAR(img[i].x, ours[i].x(), 1e-6);
      EXPECT_NEAR(img[i].y, ours[i].y(), 1e-6);
    }
  }
}

TEST(CameraModel, AgreesWithOpenCvFisheye) {
  const CameraIntrinsics intr = Equidistant();
  const CameraModel cam(intr);
  std::vector<cv::Point3d> obj;
  std::vector<Eigen::Vector2d> ours;
  for (const auto& xn : SampleNormalisedPoints(cam)) {
    const double z = 1.7;
    const Eigen::Vector3d p(xn.x() * z, xn.y() * z, z);
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.Project(p, &uv));
    obj.emplace_back(p.x(), p.y(), p.z());
    ours.push_back(uv);
  }
  const cv::Matx33d K(intr.fu_px, 0, intr.cu_px, 0, intr.fv_px, intr.cv_px, 0, 0, 1);
  const cv::Vec4d D(intr.distortion_coeffs(0), intr.distortion_coeffs(1),
                    intr.distortion_coeffs(2), intr.distortion_coeffs(3));
  std::vector<cv::Point2d> img;
  cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  ASSERT_EQ(img.size(), ours.size());
  for (size_t i = 0; i < img.size(); ++i) {
    EXPECT_NEAR(img[i].x, ours[i].x(), 1e-6);
    EXPECT_NEAR(img[i].y, ours[i].y(), 1e-6);
  }
}

TEST(CameraModel, AgreesWithOpenCvUndistortPoints) {
  // cv::undistortPoints with a tight termination criterion is an independent inverse.
  const CameraIntrinsics intr = sim::CameraSimConfig::EurocIntrinsics();
  const CameraModel cam(intr);
  std::vector<cv::Point2d> px;
  for (int v = 0; v < intr.height_px; v += 24) {
    for (int u = 0; u < intr.width_px; u += 24) px.emplace_back(u, v);
  }
  px.emplace_back(0.0, 0.0);
  px.emplace_back(751.0, 479.0);
  const cv::Matx33d K(intr.fu_px, 0, intr.cu_px, 0, intr.fv_px, intr.cv_px, 0, 0, 1);
  const cv::Vec4d D(intr.distortion_coeffs(0), intr.distortion_coeffs(1),
                    intr.distortion_coeffs(2), intr.distortion_coeffs(3));
  std::vector<cv::Point2d> und;
  cv::undistortPoints(px, und, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 1000, 1e-15));
  for (size_t i = 0; i < px.size(); ++i) {
    Eigen::Vector2d xn;
    ASSERT_TRUE(cam.Undistort(Eigen::Vector2d(px[i].x, px[i].y), &xn));
    // Compare in pixels of the undistorted pinhole image.
    EXPECT_NEAR(xn.x() * intr.fu_px, und[i].x * intr.fu_px, 1e-6) << px[i];
    EXPECT_NEAR(xn.y() * intr.fv_px, und[i].y * intr.fv_px, 1e-6) << px[i];
  }
}

TEST(CameraModel, UndistortsEveryRealEurocDetection) {
  // Real AprilGrid corner detections of the EuRoC imu_april run (raw distorted pixels).
  const std::string path = testing::RepoDataPath("euroc_imu_april/mav0/cam0/features.csv");
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << path;
  std::string line;
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  size_t n = 0;
  double max_err_px = 0.0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t c2 = line.find(',', line.find(',') + 1);
    const size_t c3 = line.find(',', c2 + 1);
    const Eigen::Vector2d uv(std::stod(line.substr(c2 + 1, c3 - c2 - 1)), std::stod(line.substr(c3 + 1)));
    Eigen::Vector2d xn;
    ASSERT_TRUE(cam.Undistort(uv, &xn)) << "line " << n + 2 << ": " << uv.transpose();
    max_err_px = std::max(max_err_px, (cam.DistortAndProject(xn) - uv).norm());
    ++n;
  }
  EXPECT_GT(n, 100000u);
  EXPECT_LT(max_err_px, 1e-6);
}

TEST(CameraModel, ProjectRejectsPointsBehindAndInImage) {
  const CameraModel cam(sim::CameraSimConfig::EurocIntrinsics());
  Eigen::Vector2d uv;
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.1, 0.1, -1.0), &uv));
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.1, 0.1, 1e-4), &uv));
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(0.1, 0.1, 0.5), &uv, nullptr, 1.0));
  EXPECT_FALSE(cam.Project(Eigen::Vector3d(NAN, 0.1, 2.0), &uv));
  ASSERT_TRUE(cam.Project(Eigen::Vector3d(0.0, 0.0, 2.0), &uv));
  EXPECT_NEAR(uv.x(), 367.215, 1e-12);
  EXPECT_NEAR(uv.y(), 248.375, 1e-12);
  EXPECT_TRUE(cam.InImage(uv));
  EXPECT_TRUE(cam.InImage(Eigen::Vector2d(0.0, 0.0)));
  EXPECT_TRUE(cam.InImage(Eigen::Vector2d(751.0, 479.0)));
  EXPECT_FALSE(cam.InImage(Eigen::Vector2d(752.0, 10.0)));
  EXPECT_FALSE(cam.InImage(Eigen::Vector2d(-0.6, 10.0)));
  EXPECT_FALSE(cam.InImage(Eigen::Vector2d(5.0, 10.0), 10.0));
  EXPECT_TRUE(cam.InImage(Eigen::Vector2d(20.0, 20.0), 10.0));
}

}  // namespace
}  // namespace tdvio

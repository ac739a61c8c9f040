#include "tdvio/core/calibration.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "tdvio/core/time.h"

namespace tdvio {
namespace {

CameraIntrinsics EurocIntrinsics() {
  CameraIntrinsics c;
  c.fu_px = 458.654; c.fv_px = 457.296; c.cu_px = 367.215; c.cv_px = 248.375;
  c.distortion = DistortionModel::kRadtan;
  c.distortion_coeffs << -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05;
  c.width_px = 752; c.height_px = 480;
  return c;
}

TEST(CameraIntrinsics, ValidateNamesTheProblem) {
  CameraIntrinsics c = EurocIntrinsics();
  EXPECT_EQ(c.validate(), "");
  c.fu_px = -1;
  EXPECT_NE(c.validate().find("focal"), std::string::npos);
  c = EurocIntrinsics();
  c.distortion_coeffs[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(c.validate().find("distortion"), std::string::npos);
  c = EurocIntrinsics();
  c.width_px = 0;
  EXPECT_NE(c.validate().find("resolution"), std::string::npos);
}

TEST(DistortionModel, ParsesKalibrAndEurocNames) {
  DistortionModel m;
  ASSERT_TRUE(ParseDistortionModel("radtan", &m));
  EXPECT_EQ(m, DistortionModel::kRadtan);
  ASSERT_TRUE(ParseDistortionModel("radial-tangential", &m));
  EXPECT_EQ(m, DistortionModel::kRadtan);
  ASSERT_TRUE(ParseDistortionModel("equidistant", &m));
  EXPECT_EQ(m, DistortionModel::kEquidistant);
  EXPECT_EQ(DistortionModelName(m), "equidistant");
  EXPECT_FALSE(ParseDistortionModel("fov", &m));
}

TEST(CameraImuCalibration, TransformRoundTrip) {
  CameraImuCalibration calib;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.1, -0.2, 0.05);
  calib.set_T_C_I(T);
  EXPECT_TRUE(calib.T_C_I().isApprox(T, 1e-12));
  // p_C_I is the origin of I in C: T_C_I * 0 = p_C_I.
  EXPECT_TRUE((calib.T_C_I() * Eigen::Vector3d::Zero()).isApprox(calib.p_C_I));
}

TEST(ImuNoise, ValidateRejectsNonPositive) {
  ImuNoise n{1.6968e-4, 1.9393e-5, 2e-3, 3e-3, 200.0};
  EXPECT_EQ(n.validate(), "");
  n.accel_random_walk = 0.0;
  EXPECT_NE(n.validate().find("accelerometer_random_walk"), std::string::npos);
  n = ImuNoise{1.6968e-4, 1.9393e-5, 2e-3, 3e-3, -1};
  EXPECT_NE(n.validate().find("update_rate"), std::string::npos);
}

TEST(Time, NanosecondConversionsAreExact) {
  EXPECT_EQ(SecondsToNs(1.5), 1500000000);
  EXPECT_EQ(SecondsToNs(-0.025), -25000000);
  EXPECT_DOUBLE_EQ(DtSeconds(1404733405782799872, 1404733405732800000), 0.049999872);
}

}  // namespace
}  // namespace tdvio

#include "tdvio/eval/calibration_error.h"

#include <gtest/gtest.h>

#include "math/so3.h"

namespace tdvio {
namespace eval {
namespace {

TEST(CompareCalibration, RecoversKnownPerturbation) {
  CameraImuCalibration truth;
  truth.q_C_I = so3::ExpQuat(Eigen::Vector3d(0.3, -1.2, 0.4));
  truth.p_C_I = Eigen::Vector3d(0.06, -0.02, 0.01);
  truth.td_s = 0.025;
  CameraImuCalibration est = truth;
  const Eigen::Vector3d dphi(0.001, -0.002, 0.0015);
  est.q_C_I = so3::ExpQuat(dphi) * truth.q_C_I;
  est.p_C_I += Eigen::Vector3d(0.001, 0.002, -0.003);
  est.td_s = 0.0251;
  const CalibrationError e = CompareCalibration(est, truth);
  EXPECT_NEAR(e.td_error_s, 1e-4, 1e-15);
  EXPECT_TRUE(e.rotation_error_vec_rad.isApprox(dphi, 1e-9));
  EXPECT_NEAR(e.rotation_error_rad, dphi.norm(), 1e-12);
  EXPECT_TRUE(e.translation_error_m.isApprox(Eigen::Vector3d(0.001, 0.002, -0.003), 1e-12));
  const CalibrationError zero = CompareCalibration(truth, truth);
  EXPECT_NEAR(zero.rotation_error_rad, 0.0, 1e-12);
}

}  // namespace
}  // namespace eval
}  // namespace tdvio

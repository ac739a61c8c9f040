// The gyro bias start of TD-ICP's IMU curve from the rates (calib/gyro_bias_from_rates.h):
// on a synthetic rotation with a known bias, rotation R_S_D and tau, with board-pose
// outliers, and the refusal when too few intervals overlap the IMU.
#include "calib/gyro_bias_from_rates.h"

#include <gtest/gtest.h>

#include "synthetic_curves.h"

namespace tdvio {
namespace {

// Gyro samples of SyntheticR_W_D's body rate (central differences) plus bias, at rate_hz.
std::vector<ImuSample> SyntheticGyro(double duration_s, double rate_hz, const Eigen::Vector3d& bg) {
  std::vector<ImuSample> imu;
  const double h = 1e-5;
  for (int k = 0; k <= static_cast<int>(duration_s * rate_hz); ++k) {
    const double t = k / rate_hz;
    ImuSample s;
    s.t_ns = testing::ToNs(t);
    s.w_I_rad_s = so3::Log(testing::SyntheticR_W_D(t - h).transpose() * testing::SyntheticR_W_D(t + h)) /
                      (2 * h) + bg;
    imu.push_back(s);
  }
  return imu;
}

// Source samples R_W_S = R_W_D R_D_S at rate_hz, stamped t + tau; every outlier_every-th
// one turned by 20 deg (0: none).
OrientationCurve SyntheticSource(double duration_s, double rate_hz, const Eigen::Quaterniond& q_S_D,
                                 double tau_s, int outlier_every) {
  OrientationCurve c;
  for (int k = 0; k <= static_cast<int>(duration_s * rate_hz); ++k) {
    const double t = k / rate_hz;
    Eigen::Matrix3d R_W_S = testing::SyntheticR_W_D(t) * q_S_D.toRotationMatrix().transpose();
    if (outlier_every > 0 && k % outlier_every == 3) R_W_S = R_W_S * so3::Exp(Eigen::Vector3d(0.35, 0, 0));
    OrientationSample s;
    s.t_ns = testing::ToNs(t + tau_s);
    s.rho = mrp::FromRotationMatrix(R_W_S);
    c.push_back(s);
  }
  return c;
}

const Eigen::Quaterniond kQ_S_D(so3::ExpQuat(Eigen::Vector3d(0.4, -1.2, 0.7)));
const Eigen::Vector3d kBias(0.02, -0.03, 0.08);

TEST(GyroBiasFromRates, RecoversTheBiasThroughTheRotationAndTau) {
  const double tau = 0.035;
  const std::vector<ImuSample> imu = SyntheticGyro(30.0, 200.0, kBias);
  const OrientationCurve source = SyntheticSource(29.0, 20.0, kQ_S_D, tau, 0);
  const RateBias b = GyroBiasFromRates(source, imu, kQ_S_D, tau);
  ASSERT_TRUE(b.ok);
  EXPECT_GT(b.intervals, 500);
  EXPECT_LT((b.bg_rad_s - kBias).norm(), 2e-3) << b.bg_rad_s.transpose();
  // With the rotation taken the wrong way round the rates do not line up (0.038 rad/s off:
  // the oscillating rates average out, which is also why a 10 deg error of the guess is fine).
  const RateBias wrong = GyroBiasFromRates(source, imu, kQ_S_D.conjugate(), tau);
  EXPECT_GT((wrong.bg_rad_s - kBias).norm(), 0.01) << wrong.bg_rad_s.transpose();
}

TEST(GyroBiasFromRates, MedianIgnoresPoseOutliersAndAFairTauError) {
  const std::vector<ImuSample> imu = SyntheticGyro(30.0, 200.0, kBias);
  const OrientationCurve source = SyntheticSource(29.0, 20.0, kQ_S_D, 0.035, 10);
  // Tau 20 ms off and 10 % of the poses 20 deg off (each spoils two intervals).
  const RateBias b = GyroBiasFromRates(source, imu, kQ_S_D, 0.015);
  ASSERT_TRUE(b.ok);
  EXPECT_LT((b.bg_rad_s - kBias).norm(), 0.01) << b.bg_rad_s.transpose();
}

TEST(GyroBiasFromRates, RefusesWithoutEnoughOverlap) {
  const std::vector<ImuSample> imu = SyntheticGyro(1.0, 200.0, kBias);
  const OrientationCurve source = SyntheticSource(29.0, 20.0, kQ_S_D, 5.0, 0);  // after the IMU
  const RateBias b = GyroBiasFromRates(source, imu, kQ_S_D, 0.0);
  EXPECT_FALSE(b.ok);
  EXPECT_EQ(b.intervals, 0);
}

}  // namespace
}  // namespace tdvio

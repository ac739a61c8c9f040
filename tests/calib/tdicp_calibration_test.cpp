// TD-ICP on simulated board runs (ks-board, Kelly & Sukhatme sec. 6): the sign of tau
// against tdvio's td pinned with the simulator (t_imu = t_cam + td), and what happens when
// TD-ICP cannot answer.
#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/calib/tdicp_bootstrap.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "eval/tdicp_monte_carlo.h"
#include "math/mrp.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/simulator.h"

namespace tdvio {
namespace {

sim::SimulatedRun KsBoard(int which, double td_s, uint64_t seed) {
  sim::SimulationConfig c = PaperBoardConfig(which);
  c.time_offset.td0_s = td_s;
  return sim::Simulate(c, seed);
}

CameraImuCalibration Guess(const sim::SimulatedRun& run, const Eigen::Vector3d& off_deg) {
  CameraImuCalibration g = run.truth.calib;
  g.q_C_I = run.truth.calib.q_C_I * so3::ExpQuat(off_deg * kDegToRad);
  g.td_s = 0.0;
  return g;
}

class TdIcpSign : public ::testing::TestWithParam<double> {};

TEST_P(TdIcpSign, TdOfTheSimulatorIsMinusTau) {
  const double td = GetParam();
  const sim::SimulatedRun run = KsBoard(3, td, 21);
  TdIcpCalibrationOptions o;
  o.board.pixel_sigma_px = run.truth.pixel_noise_px;
  const TdIcpCalibration c =
      CalibrateTdIcp(run.dataset, Guess(run, {5, -5, 5}), run.truth.noise.gyro_noise_density, o);
  ASSERT_TRUE(c.ok) << c.message;
  EXPECT_NEAR(c.calib.td_s, td, 1e-3);
  EXPECT_NEAR(c.result.tau_s, -td, 1e-3);
  EXPECT_LT(so3::LogQuat(c.calib.q_C_I.conjugate() * run.truth.calib.q_C_I).norm() * kRadToDeg, 0.3);
  EXPECT_EQ(c.calib.p_C_I, run.truth.calib.p_C_I);  // the input's translation
  EXPECT_GT(c.rotation_change_deg, 5.0);
}

INSTANTIATE_TEST_SUITE_P(Signs, TdIcpSign, ::testing::Values(0.040, -0.040));

TEST(TdIcpCalibration, SaysWhyWhenThereIsTooLittleRotation) {
  const sim::SimulatedRun run = KsBoard(1, 0.01, 2);
  TdIcpCalibrationOptions o;
  o.min_rotation_rad = 3.0;
  const TdIcpCalibration c =
      CalibrateTdIcp(run.dataset, Guess(run, {0, 0, 0}), run.truth.noise.gyro_noise_density, o);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.message.find("too little rotation"), std::string::npos) << c.message;
  EXPECT_EQ(c.calib.td_s, 0.0);  // the input's
  o = TdIcpCalibrationOptions();
  o.start_s = 4.8;
  const TdIcpCalibration few =
      CalibrateTdIcp(run.dataset, Guess(run, {0, 0, 0}), run.truth.noise.gyro_noise_density, o);
  EXPECT_FALSE(few.ok);
  EXPECT_NE(few.message.find("too few frames"), std::string::npos) << few.message;
  Dataset no_board = run.dataset;
  no_board.landmarks.clear();
  EXPECT_THROW(CalibrateTdIcp(no_board, Guess(run, {0, 0, 0}), 1e-3, TdIcpCalibrationOptions()),
               InputError);
}

}  // namespace
}  // namespace tdvio

namespace tdvio {
namespace {

// A long recording of a gyro with a large bias and no rest period (EuRoC's ADIS16448:
// 0.08 rad/s on z, 5.8 rad of drift over its 72 s calibration run): the fit's first-order
// bias correction cannot reach it from zero, so the bias starts from the rates.
TEST(TdIcpCalibration, LongRecordingWithALargeBiasAndNoRest) {
  sim::SimulationConfig c = PaperBoardConfig(3);
  c.duration_s = 60.0;
  c.imu.bg0_rad_s = Eigen::Vector3d(0.02, -0.03, 0.08);
  c.time_offset.td0_s = -0.020;
  const sim::SimulatedRun run = sim::Simulate(c, 41);
  TdIcpCalibrationOptions o;
  o.board.pixel_sigma_px = run.truth.pixel_noise_px;
  const TdIcpCalibration r =
      CalibrateTdIcp(run.dataset, Guess(run, {5, -5, 5}), run.truth.noise.gyro_noise_density, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_FALSE(r.bias_from_rest);
  EXPECT_NEAR(r.calib.td_s, -0.020, 0.5e-3);
  EXPECT_LT(so3::LogQuat(r.calib.q_C_I.conjugate() * run.truth.calib.q_C_I).norm() * kRadToDeg, 0.3);
  EXPECT_LT((r.gyro_bias_rad_s - c.imu.bg0_rad_s).norm(), 2e-3) << r.gyro_bias_rad_s.transpose();
}

TEST(TdIcpBootstrap, SeedsTdRotationAndInflatedPriors) {
  const sim::SimulatedRun run = KsBoard(3, -0.150, 31);
  TdIcpBootstrapOptions o;
  o.window_s = 5.0;
  o.calibration.board.pixel_sigma_px = run.truth.pixel_noise_px;
  const TdIcpBootstrap b =
      BootstrapTdIcp(run.dataset, Guess(run, {6, -6, 6}), run.truth.noise.gyro_noise_density, o);
  ASSERT_TRUE(b.ok) << b.message;
  EXPECT_NE(b.message.find("window [0, 5] s"), std::string::npos) << b.message;
  EXPECT_NEAR(b.seeded.td_s, -0.150, 1e-3);
  EXPECT_LT(so3::LogQuat(b.seeded.q_C_I.conjugate() * run.truth.calib.q_C_I).norm() * kRadToDeg, 0.3);
  EXPECT_GE(b.td_prior_sigma_s, o.min_td_sigma_s);
  EXPECT_GE(b.td_prior_sigma_s, o.prior_inflation * b.calibration.td_sigma_s);
  EXPECT_GE(b.rotation_prior_sigma_rad, o.min_rotation_sigma_rad);
}

TEST(TdIcpBootstrap, KeepsTheGuessAndSaysWhyWhenNoWindowAnswers) {
  const sim::SimulatedRun run = KsBoard(1, 0.02, 32);
  TdIcpBootstrapOptions o;
  o.window_s = 2.0;
  o.step_s = 1.0;
  o.calibration.min_rotation_rad = 3.0;
  const CameraImuCalibration guess = Guess(run, {1, 2, 3});
  const TdIcpBootstrap b = BootstrapTdIcp(run.dataset, guess, run.truth.noise.gyro_noise_density, o);
  EXPECT_FALSE(b.ok);
  EXPECT_GT(b.windows_tried, 2);
  EXPECT_NE(b.message.find("too little rotation"), std::string::npos) << b.message;
  EXPECT_NE(b.message.find("configured guess"), std::string::npos) << b.message;
  EXPECT_EQ(b.seeded.td_s, guess.td_s);
  EXPECT_TRUE(b.seeded.q_C_I.isApprox(guess.q_C_I));
  o.prior_inflation = 0.5;
  EXPECT_EQ(o.validate(), "bootstrap.prior_inflation must be finite and >= 1 (got 0.5)");
}

}  // namespace
}  // namespace tdvio

// The batch calibration on simulated board recordings with known truth (the main oracle):
// td, T_C_I recovered from a seed that is off, within a few of its own sigmas; bad input
// and options refused with the reason.
#include <gtest/gtest.h>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/sim_config.h"
#include "sim/simulator.h"
#include "calib/batch_test_seed.h"

namespace tdvio {
namespace {

using testing::OffSeed;

struct Errors {
  double rot_rad, trans_m, td_s;
};
Errors ErrorsOf(const BatchCalibrationResult& r, const sim::SimTruth& truth) {
  return {so3::LogQuat(truth.calib.q_C_I.conjugate() * r.calib.q_C_I).norm(),
          (r.calib.p_C_I - truth.calib.p_C_I).norm(), r.calib.td_s - truth.calib.td_s};
}

TEST(BatchCalibration, RecoversTdAndExtrinsicsOnSimulatedBoardRecordings) {
  for (const char* scenario : {"ks-board1", "ks-board2"}) {
    SCOPED_TRACE(scenario);
    sim::SimulationConfig config = sim::ScenarioConfig(scenario);
    config.duration_s = 20;
    const sim::SimulatedRun run = sim::Simulate(config, 5);
    BatchCalibrationOptions o;
    o.corner_sigma_px = run.truth.pixel_noise_px;
    const BatchCalibrationResult r = CalibrateBatch(run.dataset, run.truth.noise, OffSeed(run.truth), o);
    const Errors e = ErrorsOf(r, run.truth);
    ASSERT_TRUE(r.covariance_ok);
    EXPECT_GT(r.frames_used, 250);
    // Within 4 sigma of the truth, and the sigmas themselves small.
    EXPECT_LT(std::abs(e.td_s), 4.0 * r.sigmas.td_sigma_s) << "td error " << e.td_s * 1e3 << " ms";
    EXPECT_LT(r.sigmas.td_sigma_s, 0.3e-3);
    EXPECT_LT(e.rot_rad, 4.0 * r.sigmas.rot_sigma_rad.norm()) << e.rot_rad * kRadToDeg << " deg";
    EXPECT_LT(e.trans_m, 4.0 * r.sigmas.trans_sigma_m.norm()) << e.trans_m * 1e3 << " mm";
    EXPECT_LT(e.rot_rad, 0.1 * kDegToRad);
    EXPECT_LT(e.trans_m, 0.005);
    // The corner residuals at the solution are the simulated noise (0.5 px per axis).
    EXPECT_NEAR(r.reprojection.std_uv.x(), run.truth.pixel_noise_px, 0.1);
    // (The seed's PnP poses fit the corners alone; its cost is the IMU's disagreement.)
    EXPECT_LT(r.cost_final, 0.05 * r.cost_seed);
    EXPECT_NEAR(r.reduced_chi2, 1.0, 0.2);
    EXPECT_GT(r.solves, 1);  // td moved by 25 ms: the nodes were re-placed
    // Gravity in B is the truth's.
    const Eigen::Vector3d g_true =
        run.truth.T_G_B.linear().transpose() * Eigen::Vector3d(0, 0, -run.truth.gravity_mps2);
    EXPECT_LT(std::acos(std::min(1.0, g_true.normalized().dot(r.g_B.normalized()))), 0.01);
  }
}

// Readings distorted by known scale and misalignment (the inverse of the model's correction,
// batch_calibration.h): the scale-misalignment model recovers them within its sigmas and
// keeps td and the extrinsics.
TEST(BatchCalibration, RecoversImuScaleAndMisalignment) {
  sim::SimulationConfig config = sim::ScenarioConfig("ks-board2");
  config.duration_s = 30;
  sim::SimulatedRun run = sim::Simulate(config, 8);
  ImuIntrinsicsVector truth = ImuIntrinsicsVector::Zero();
  for (int i = 0; i < kSizeEffectOffset; ++i) truth[i] = 4e-3 * std::sin(0.7 + 1.9 * i);
  Eigen::Matrix3d S_g, S_a = Eigen::Matrix3d::Zero();
  for (int r = 0; r < 3; ++r) for (int c = 0; c < 3; ++c) S_g(r, c) = truth[3 * r + c];
  S_a(0, 0) = truth[9]; S_a(0, 1) = truth[10]; S_a(0, 2) = truth[11];
  S_a(1, 1) = truth[12]; S_a(1, 2) = truth[13]; S_a(2, 2) = truth[14];
  const Eigen::Matrix3d Mg = (Eigen::Matrix3d::Identity() + S_g).inverse();
  const Eigen::Matrix3d Ma = (Eigen::Matrix3d::Identity() + S_a).inverse();
  for (ImuSample& x : run.dataset.imu) {
    x.w_I_rad_s = Mg * x.w_I_rad_s;
    x.a_I_mps2 = Ma * x.a_I_mps2;
  }
  BatchCalibrationOptions o;
  o.corner_sigma_px = run.truth.pixel_noise_px;
  const BatchCalibrationResult plain =
      CalibrateBatch(run.dataset, run.truth.noise, OffSeed(run.truth), o);
  o.imu_model = BatchImuModel::kScaleMisalignment;
  const BatchCalibrationResult r = CalibrateBatch(run.dataset, run.truth.noise, OffSeed(run.truth), o);
  ASSERT_TRUE(r.covariance_ok);
  double worst = 0;
  for (int i = 0; i < kSizeEffectOffset; ++i) {
    ASSERT_GT(r.imu_intrinsics_sigma[i], 0.0) << i;
    worst = std::max(worst, std::abs(r.imu_intrinsics[i] - truth[i]) / r.imu_intrinsics_sigma[i]);
  }
  EXPECT_LT(worst, 4.5) << "largest error of an intrinsic in its sigmas";
  EXPECT_TRUE(r.imu_intrinsics.tail<6>().isZero()) << "the size effect is held at 0";
  const Errors e = ErrorsOf(r, run.truth);
  EXPECT_LT(std::abs(e.td_s), 4.0 * r.sigmas.td_sigma_s) << e.td_s * 1e3 << " ms";
  EXPECT_LT(e.rot_rad, 4.0 * r.sigmas.rot_sigma_rad.norm()) << e.rot_rad * kRadToDeg << " deg";
  EXPECT_LT(e.trans_m, 4.0 * r.sigmas.trans_sigma_m.norm()) << e.trans_m * 1e3 << " mm";
  // The IMU factors fit better than without the intrinsics.
  EXPECT_LT(r.imu.rms, plain.imu.rms);
}

// Noiseless, started at the truth: what is left is model error. The cubic readings with the
// samples' box average undone (the simulator's IMU output) leave a small fraction of the
// linear interpolation's lever-arm error (docs/RESULTS.md §13: 0.9 mm at 100 Hz).
TEST(BatchCalibration, NoiselessRunLeavesLittleModelError) {
  sim::SimulationConfig config = sim::Noiseless(sim::ScenarioConfig("ks-board1"));
  config.duration_s = 40;
  const sim::SimulatedRun run = sim::Simulate(config, 5);
  const ImuNoise weights = sim::ScenarioConfig("ks-board1").imu.noise;  // noiseless has 0
  BatchCalibrationOptions o;
  o.corner_sigma_px = 0.5;
  o.compute_covariance = false;
  auto p_error_mm = [&](const BatchCalibrationOptions& opt, double* td_error_ms) {
    const BatchCalibrationResult r =
        CalibrateBatch(run.dataset, weights, BatchSeedFromCamchain(run.truth.calib), opt);
    *td_error_ms = (r.calib.td_s - run.truth.calib.td_s) * 1e3;
    return (r.calib.p_C_I - run.truth.calib.p_C_I).norm() * 1e3;
  };
  double td_cubic = 0, td_linear = 0;
  o.imu_samples = BatchImuSamples::kAverage;
  const double cubic = p_error_mm(o, &td_cubic);
  o.imu_samples = BatchImuSamples::kPoint;
  o.imu_interpolation = BatchImuInterpolation::kLinear;
  o.imu_substeps = 1;
  const double linear = p_error_mm(o, &td_linear);
  EXPECT_LT(cubic, 0.15) << "mm";
  EXPECT_LT(std::abs(td_cubic), 0.002) << "ms";
  EXPECT_GT(linear, 3.0 * cubic) << "linear " << linear << " mm, cubic " << cubic << " mm";
}

TEST(BatchCalibration, HoldsWhatItIsToldToHold) {
  sim::SimulationConfig config = sim::ScenarioConfig("ks-board1");
  const sim::SimulatedRun run = sim::Simulate(config, 2);
  BatchSeed seed = BatchSeedFromCamchain(run.truth.calib);
  seed.calib.td_s = 0.020;
  BatchCalibrationOptions o;
  o.estimate_td = false;
  o.compute_covariance = false;
  const BatchCalibrationResult r = CalibrateBatch(run.dataset, run.truth.noise, seed, o);
  EXPECT_EQ(r.calib.td_s, 0.020);
  EXPECT_EQ(r.solves, 1);
  EXPECT_FALSE(r.covariance_ok);
}

TEST(BatchCalibration, RefusesBadInputAndOptionsWithTheReason) {
  const sim::SimulatedRun run = sim::Simulate(sim::ScenarioConfig("ks-board1"), 1);
  const BatchSeed seed = BatchSeedFromCamchain(run.truth.calib);
  BatchCalibrationOptions o;
  o.corner_sigma_px = -1;
  EXPECT_NE(o.validate().find("corner_sigma_px"), std::string::npos) << o.validate();
  BatchCalibrationOptions bad_interp;
  bad_interp.imu_interpolation = BatchImuInterpolation::kLinear;
  bad_interp.imu_samples = BatchImuSamples::kAverage;
  EXPECT_NE(bad_interp.validate().find("imu_samples"), std::string::npos) << bad_interp.validate();
  EXPECT_THROW(CalibrateBatch(run.dataset, run.truth.noise, seed, o), InputError);
  o = BatchCalibrationOptions{};
  EXPECT_EQ(o.validate(), "");
  Dataset no_board = run.dataset;
  no_board.landmarks.clear();
  try {
    CalibrateBatch(no_board, run.truth.noise, seed, o);
    ADD_FAILURE() << "no landmarks accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("landmarks"), std::string::npos) << e.what();
  }
  Dataset few = run.dataset;
  few.frames.resize(2);
  EXPECT_THROW(CalibrateBatch(few, run.truth.noise, seed, o), InputError);
  ImuNoise bad_noise = run.truth.noise;
  bad_noise.gyro_noise_density = 0;
  EXPECT_THROW(CalibrateBatch(run.dataset, bad_noise, seed, o), InputError);
}

}  // namespace
}  // namespace tdvio

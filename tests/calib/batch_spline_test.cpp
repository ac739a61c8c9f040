// The batch calibration with the spline motion model on simulated board recordings with
// known truth (the main oracle): td and T_C_I recovered from a seed that is off, within a
// few of their own sigmas; the options it refuses, with the reason.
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

struct Case {
  const char* scenario;
  int order;
  double knots_per_s;
};

TEST(BatchSpline, RecoversTdAndExtrinsicsOnSimulatedBoardRecordings) {
  for (const Case& c : {Case{"ks-board1", 6, 50.0}, Case{"ks-board2", 4, 50.0}}) {
    SCOPED_TRACE(std::string(c.scenario) + " order " + std::to_string(c.order));
    sim::SimulationConfig config = sim::ScenarioConfig(c.scenario);
    config.duration_s = 15;
    const sim::SimulatedRun run = sim::Simulate(config, 5);
    BatchCalibrationOptions o;
    o.motion = BatchMotionModel::kSpline;
    o.spline_order = c.order;
    o.spline_knots_per_s = c.knots_per_s;
    o.corner_sigma_px = run.truth.pixel_noise_px;
    const BatchCalibrationResult r =
        CalibrateBatch(run.dataset, run.truth.noise, OffSeed(run.truth), o);
    ASSERT_TRUE(r.covariance_ok);
    EXPECT_TRUE(r.converged) << r.message;
    EXPECT_EQ(r.motion, BatchMotionModel::kSpline);
    EXPECT_EQ(r.spline_order, c.order);
    EXPECT_GT(r.spline_pose_knots, 14 * c.knots_per_s);
    EXPECT_GT(r.frames_used, 180);
    const double rot = so3::LogQuat(run.truth.calib.q_C_I.conjugate() * r.calib.q_C_I).norm();
    const double trans = (r.calib.p_C_I - run.truth.calib.p_C_I).norm();
    const double td = r.calib.td_s - run.truth.calib.td_s;
    EXPECT_LT(std::abs(td), 4.0 * r.sigmas.td_sigma_s) << "td error " << td * 1e3 << " ms";
    EXPECT_LT(r.sigmas.td_sigma_s, 0.3e-3);
    EXPECT_LT(rot, 4.0 * r.sigmas.rot_sigma_rad.norm()) << rot * kRadToDeg << " deg";
    EXPECT_LT(trans, 4.0 * r.sigmas.trans_sigma_m.norm()) << trans * 1e3 << " mm";
    EXPECT_LT(rot, 0.1 * kDegToRad);
    EXPECT_LT(trans, 0.005);
    // The corner residuals at the solution are the simulated noise (0.5 px per axis); the
    // whitened IMU samples below their 6 dof by what the knots absorb (at 50 knots/s and
    // 100 Hz, 6 of every 12 residuals per second: rms ~ sqrt(3)).
    EXPECT_NEAR(r.reprojection.std_uv.x(), run.truth.pixel_noise_px, 0.1);
    EXPECT_GT(r.imu.rms, 1.2);
    EXPECT_LT(r.imu.rms, std::sqrt(6.0));
    // The bias splines' random-walk residuals count more than they inform (a smooth spline's
    // integrated squared derivative is far below its residual count), so the reduced chi2 of
    // a consistent fit sits below 1 (0.79 for order 6 here).
    EXPECT_GT(r.reduced_chi2, 0.6);
    EXPECT_LT(r.reduced_chi2, 1.2);
    EXPECT_GT(r.solves, 1);  // td moved by 25 ms: the corners were re-placed on the spline
    const Eigen::Vector3d g_true =
        run.truth.T_G_B.linear().transpose() * Eigen::Vector3d(0, 0, -run.truth.gravity_mps2);
    EXPECT_LT(std::acos(std::min(1.0, g_true.normalized().dot(r.g_B.normalized()))), 0.01);
    // The trajectory is the spline's at the frames: the truth's gyro bias is small.
    ASSERT_EQ(static_cast<int64_t>(r.trajectory.size()), r.frames_used);
  }
}

TEST(BatchSpline, OptionsItCannotHonourAreRefusedWithTheReason) {
  BatchCalibrationOptions o;
  o.motion = BatchMotionModel::kSpline;
  EXPECT_EQ(o.validate(), "");
  o.imu_model = BatchImuModel::kScaleMisalignment;
  EXPECT_NE(o.validate().find("imu_model"), std::string::npos) << o.validate();
  o.imu_model = BatchImuModel::kCalibrated;
  o.imu_samples = BatchImuSamples::kAverage;
  EXPECT_NE(o.validate().find("imu_samples"), std::string::npos) << o.validate();
  o.imu_samples = BatchImuSamples::kPoint;
  o.spline_order = 5;
  EXPECT_NE(o.validate().find("spline_order"), std::string::npos) << o.validate();
  o.spline_order = 6;
  o.spline_knots_per_s = 0;
  EXPECT_NE(o.validate().find("spline_knots_per_s"), std::string::npos) << o.validate();
  // The discrete model keeps its IMU intrinsics.
  o = BatchCalibrationOptions{};
  o.imu_model = BatchImuModel::kScaleMisalignment;
  EXPECT_EQ(o.validate(), "");

  sim::SimulationConfig config = sim::ScenarioConfig("ks-board1");
  config.duration_s = 3;
  const sim::SimulatedRun run = sim::Simulate(config, 5);
  o = BatchCalibrationOptions{};
  o.motion = BatchMotionModel::kSpline;
  o.imu_model = BatchImuModel::kScaleMisalignment;
  EXPECT_THROW(CalibrateBatch(run.dataset, run.truth.noise, OffSeed(run.truth), o), InputError);
}

}  // namespace
}  // namespace tdvio

// The batch calibration on the real EuRoC imu_april recording (the repository's copy,
// data/euroc_imu_april): started 5 deg / 5 cm off, td recovered near 0 and an injected shift
// recovered to 0.02 ms, T_cam_imu where the filter puts it (docs/RESULTS.md §13: 0.16 deg /
// 8.2 mm from EuRoC's Kalibr calibration); and tdvio_calibrate end to end.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/core/constants.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "io/temp_dir.h"
#include "math/so3.h"
#include "test_support/run_command.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

struct Fit {
  BatchCalibrationResult result;
  double rot_deg = 0, trans_mm = 0;
};

Fit FitImuApril(double shift_s) {
  const std::string dir = testing::RepoDataPath("euroc_imu_april");
  Dataset data = ReadDataset(dir);
  if (shift_s != 0) ShiftCameraStamps(&data, shift_s);
  const CameraImuCalibration guess = LoadKalibrCamchain(dir + "/initial-camchain-imucam.yaml");
  const CameraImuCalibration ref = LoadKalibrCamchain(dir + "/reference-camchain-imucam.yaml");
  Fit f;
  f.result = CalibrateBatch(data, LoadKalibrImu(dir + "/imu.yaml"), BatchSeedFromCamchain(guess),
                            BatchCalibrationOptions{});
  const Eigen::Isometry3d d = ref.T_C_I().inverse() * f.result.calib.T_C_I();
  f.rot_deg = Eigen::AngleAxisd(d.linear()).angle() * kRadToDeg;
  f.trans_mm = (f.result.calib.p_C_I - ref.p_C_I).norm() * 1e3;
  return f;
}

TEST(BatchEuroc, ImuAprilTdNearZeroInjectedShiftRecoveredExtrinsicsAsTheFilter) {
  const Fit f0 = FitImuApril(0.0);
  ASSERT_TRUE(f0.result.converged) << f0.result.message;
  ASSERT_TRUE(f0.result.covariance_ok);
  EXPECT_LT(std::abs(f0.result.calib.td_s), 0.05e-3);
  EXPECT_LT(f0.result.sigmas.td_sigma_s, 0.05e-3);
  // Where the map filter lands (§2), not EuRoC's value: the 8 mm question of issue #19.
  EXPECT_LT(f0.rot_deg, 0.3);
  EXPECT_LT(f0.trans_mm, 10.0);
  EXPECT_GT(f0.result.frames_used, 1350);
  EXPECT_LT(f0.result.reprojection.median, 0.6);
  const Fit f20 = FitImuApril(-0.020);  // camera stamps 20 ms early: td grows by 20 ms
  EXPECT_NEAR(f20.result.calib.td_s - f0.result.calib.td_s, 0.020, 0.02e-3);
  EXPECT_GT(f20.result.solves, 1);
  EXPECT_NEAR(f20.trans_mm, f0.trans_mm, 0.5);
  EXPECT_NEAR(f20.rot_deg, f0.rot_deg, 0.02);
}

using testing::Q;
const std::string kCalibrate = testing::ToolPath("tdvio_calibrate");

TEST(CalibrateCli, BadArgumentsAndInputAreExitCode2WithTheReason) {
  testing::TempDir tmp;
  const std::string dir = testing::RepoDataPath("euroc_imu_april");
  testing::CliRun r = testing::RunCommand(Q(kCalibrate) + " --dataset " + Q(dir), tmp.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("camchain"), std::string::npos) << r.err;
  const std::string common = " --dataset " + Q(dir) + " --camchain " +
                             Q(dir + "/initial-camchain-imucam.yaml") + " --imu " +
                             Q(dir + "/imu.yaml") + " --out " + Q(tmp.File("c.yaml"));
  r = testing::RunCommand(Q(kCalibrate) + common + " --seed kalibr", tmp.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  r = testing::RunCommand(Q(kCalibrate) + common + " --corner-sigma-px -1", tmp.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("corner_sigma_px"), std::string::npos) << r.err;
  const std::string bad_imu = tmp.Write("imu.yaml", "update_rate: 200\n");
  r = testing::RunCommand(Q(kCalibrate) + " --dataset " + Q(dir) + " --camchain " +
                              Q(dir + "/initial-camchain-imucam.yaml") + " --imu " + Q(bad_imu) +
                              " --out " + Q(tmp.File("c.yaml")),
                          tmp.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("imu.yaml"), std::string::npos) << r.err;
  // An output folder that cannot be made (under a file) is refused before the solve, not
  // after it.
  const std::string file = tmp.Write("a-file", "x\n");
  r = testing::RunCommand(Q(kCalibrate) + " --dataset " + Q(dir) + " --camchain " +
                              Q(dir + "/initial-camchain-imucam.yaml") + " --imu " +
                              Q(dir + "/imu.yaml") + " --out " + Q(file + "/sub/c.yaml"),
                          tmp.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot create directory"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("solve"), std::string::npos) << r.out;
}

TEST(CalibrateCli, DefaultSeedTdIcpThenFilterWritesAKalibrCamchainWithSigmasAndASummary) {
  testing::TempDir tmp;
  const std::string dir = testing::RepoDataPath("euroc_imu_april");
  const testing::CliRun r = testing::RunCommand(
      Q(kCalibrate) + " --dataset " + Q(dir) + " --camchain " +
          Q(dir + "/initial-camchain-imucam.yaml") + " --imu " + Q(dir + "/imu.yaml") +
          " --td-shift-ms 10 --out " + Q(tmp.File("c.yaml")) + " --summary " +
          Q(tmp.File("new/folder/s.json")),
      tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("TD-ICP seed: td"), std::string::npos) << r.out << r.err;  // the default
  EXPECT_NE(r.out.find("filter seed"), std::string::npos);
  EXPECT_NE(r.out.find("cam0 reprojection"), std::string::npos);
  const KalibrCamchainEntry e = ReadKalibrCamchainEntry(tmp.File("c.yaml"));
  ASSERT_TRUE(e.sigmas.has_value());
  EXPECT_NEAR(e.calib.td_s, -0.010, 0.05e-3);
  EXPECT_GT(e.sigmas->td_sigma_s, 0.0);
  const std::string json = testing::ReadText(tmp.File("new/folder/s.json"));  // made
  EXPECT_NEAR(testing::JsonNumber(json, "td_s"), e.calib.td_s, 1e-12);
  EXPECT_GT(testing::JsonNumber(json, "rms", "reprojection_px"), 0.3);
}

}  // namespace
}  // namespace tdvio

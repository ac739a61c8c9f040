// tdvio_tdicp and tdvio_replay --bootstrap tdicp on a simulated board run written to disk
// (K&S' rotation, td = -150 ms, the guess 8 deg and 150 ms off).
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/io/kalibr.h"
#include "eval/tdicp_monte_carlo.h"
#include "io/temp_dir.h"
#include "math/so3.h"
#include "sim/sim_io.h"
#include "sim/simulator.h"
#include "test_support/run_command.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::JsonNumber;
using testing::ReadText;
using testing::RunCommand;
using testing::Q;

const std::string kTdIcp = testing::ToolPath("tdvio_tdicp");
const std::string kReplay = testing::ToolPath("tdvio_replay");

class TdIcpCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kTdIcp) || !fs::exists(kReplay)) {
      GTEST_SKIP() << "tdvio_tdicp / tdvio_replay not built";
    }
    sim::SimulationConfig c = PaperBoardConfig(3);
    c.time_offset.td0_s = -0.150;
    run_ = sim::Simulate(c, 77);
    data_ = tmp_.File("run");
    sim::WriteSimulatedRun(data_, run_);
    CameraImuCalibration guess = run_.truth.calib;
    guess.td_s = 0.0;
    guess.q_C_I = so3::ExpQuat(Eigen::Vector3d(0.1, 0.1, 0.0).normalized() * 8.0 * kDegToRad) *
                  guess.q_C_I;
    guess_ = tmp_.File("guess-camchain.yaml");
    WriteKalibrCamchain(guess_, guess);
  }
  std::string Common() const {
    return "--dataset " + Q(data_) + " --camchain " + Q(guess_) + " --imu " +
           Q(data_ + "/imu.yaml");
  }
  testing::TempDir tmp_;
  sim::SimulatedRun run_;
  std::string data_, guess_;
};

TEST_F(TdIcpCli, WritesTheCamchainAndTheJsonWithTheRecoveredTdAndRotation) {
  const std::string out = tmp_.File("out/calibration.yaml");
  const CliRun r = RunCommand(Q(kTdIcp) + " " + Common() + " --max-delay-s 0.3 --out " + Q(out),
                              tmp_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  bool has_T = false;
  const CameraImuCalibration c = LoadKalibrCamchain(out, "cam0", &has_T);
  ASSERT_TRUE(has_T);
  EXPECT_NEAR(c.td_s, -0.150, 1e-3);
  EXPECT_LT(so3::LogQuat(c.q_C_I.conjugate() * run_.truth.calib.q_C_I).norm() * kRadToDeg, 0.3);
  EXPECT_LT((c.p_C_I - run_.truth.calib.p_C_I).norm(), 1e-9);  // the input's translation
  const std::string yaml = ReadText(out);
  EXPECT_NE(yaml.find("translation of\n# T_cam_imu is the INPUT's"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("timeshift_cam_imu_sigma"), std::string::npos) << yaml;
  const std::string js = ReadText(tmp_.File("out/tdicp.json"));
  EXPECT_NEAR(JsonNumber(js, "td_s"), -0.150, 1e-3);
  for (const char* k : {"history", "residual_rms_deg", "inliers", "iterations", "wall_s",
                        "rotation_change_deg", "cross_correlation_td_s"}) {
    EXPECT_NE(js.find("\"" + std::string(k) + "\""), std::string::npos) << k;
  }
  EXPECT_GT(JsonNumber(js, "iterations"), 1.0);
}

TEST_F(TdIcpCli, RefusesAnUnknownSourceAndSaysWhenThereIsNoAnswer) {
  CliRun r = RunCommand(Q(kTdIcp) + " " + Common() + " --source lidar --out " +
                            Q(tmp_.File("o/c.yaml")), tmp_.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--source"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tracks"), std::string::npos) << r.err;
  // A window of 0.3 s holds too few frames: exit 3, the reason, and tdicp.json saying it.
  r = RunCommand(Q(kTdIcp) + " " + Common() + " --duration-s 0.3 --out " +
                     Q(tmp_.File("few/c.yaml")), tmp_.path());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("too few frames"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp_.File("few/c.yaml")));
  EXPECT_NE(ReadText(tmp_.File("few/tdicp.json")).find("too few frames"), std::string::npos);
}

// Board observations from the images (--target): a ks-board1 run rendered by tdvio_sim.
TEST(TdIcpImagesCli, CornersDetectedInRenderedImagesGiveTheTd) {
  const std::string sim = testing::ToolPath("tdvio_sim");
  if (!fs::exists(kTdIcp) || !fs::exists(sim)) GTEST_SKIP() << "tdvio_tdicp / tdvio_sim not built";
  testing::TempDir tmp;
  const std::string d = tmp.File("rendered");
  const CliRun s = RunCommand(Q(sim) + " --scenario ks-board1 --seed 5 --td-ms 20 --render --out " + Q(d),
                              tmp.path());
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string out = tmp.File("out/calibration.yaml");
  const CliRun r = RunCommand(Q(kTdIcp) + " --dataset " + Q(d) + " --camchain " +
                                  Q(d + "/camchain-imucam.yaml") + " --imu " + Q(d + "/imu.yaml") +
                                  " --target " + Q(d + "/aprilgrid.yaml") +
                                  " --rotation-offset-deg 5 --out " + Q(out),
                              tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const CameraImuCalibration c = LoadKalibrCamchain(out);
  EXPECT_NEAR(c.td_s, 0.020, 1e-3);
}

// The tracks source on a simulated VIO run (no board): tdvio_sim writes it, tdvio_tdicp
// --source tracks recovers its td and says how the curve was made in tdicp.json.
TEST(TdIcpTracksCli, RecoversTheTdOfASimulatedVioRun) {
  const std::string sim = testing::ToolPath("tdvio_sim");
  if (!fs::exists(kTdIcp) || !fs::exists(sim)) GTEST_SKIP() << "tdvio_tdicp / tdvio_sim not built";
  testing::TempDir tmp;
  const std::string d = tmp.File("vio");
  const CliRun s = RunCommand(Q(sim) + " --scenario qs-vio --seed 8 --td-ms -40 --out " + Q(d), tmp.path());
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string out = tmp.File("out/calibration.yaml");
  const CliRun r = RunCommand(Q(kTdIcp) + " --dataset " + Q(d) + " --camchain " +
                                  Q(d + "/camchain-imucam.yaml") + " --imu " + Q(d + "/imu.yaml") +
                                  " --source tracks --pixel-sigma-px 0.5 --rotation-offset-deg 5 --out " + Q(out),
                              tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NEAR(LoadKalibrCamchain(out).td_s, -0.040, 2e-3);
  const std::string json = ReadText(tmp.File("out/tdicp.json"));
  EXPECT_NE(json.find("\"source\": \"tracks\""), std::string::npos) << json.substr(0, 400);
  EXPECT_NE(json.find("\"steps_essential\""), std::string::npos);
}

// The basin case of docs/RESULTS.md sec. 10 on the real board shipped in data/: 10 deg and
// 150 ms off (injected), the filter starts from TD-ICP's answer and ends at the shift.
// The default window is the whole recording: 72 s of an ADIS16448 with 0.08 rad/s of gyro
// bias and no rest period (5.8 rad of drift from a zero bias). It failed ("joint
// refinement: not converged", residual 111 deg) before the bias started from the rates.
TEST(TdIcpRealBoardCli, TheWholeRecordingWithoutARestPeriod) {
  if (!fs::exists(kTdIcp)) GTEST_SKIP() << "tdvio_tdicp not built";
  testing::TempDir tmp;
  const std::string d = testing::RepoDataPath("euroc_imu_april");
  const std::string out = tmp.File("out/calibration.yaml");
  const CliRun r = RunCommand(Q(kTdIcp) + " --dataset " + Q(d) + " --camchain " +
                                  Q(d + "/initial-camchain-imucam.yaml") + " --imu " +
                                  Q(d + "/imu.yaml") + " --rotation-offset-deg 5 --out " + Q(out),
                              tmp.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const std::string js = ReadText(tmp.File("out/tdicp.json"));
  EXPECT_EQ(JsonNumber(js, "frames_in_window"), 1439.0) << js;
  // The map filter: +0.006 ms. TD-ICP alone: -0.62 ms; refined over the corners -0.23 ms.
  EXPECT_NEAR(JsonNumber(js, "td_s"), 0.0, 0.5e-3) << js;
  EXPECT_NEAR(JsonNumber(js, "tdicp_td_s"), 0.0, 1e-3) << js;
  const CameraImuCalibration got = LoadKalibrCamchain(out);
  const CameraImuCalibration ref = LoadKalibrCamchain(d + "/reference-camchain-imucam.yaml");
  EXPECT_LT(so3::LogQuat(got.q_C_I.conjugate() * ref.q_C_I).norm() * kRadToDeg, 0.3);
}

// Issue #14 item 2 on the two 20 s windows TD-ICP alone put furthest from the map filter's
// td (+0.006 ms): -0.59 ms (0-20 s) and -0.54 ms (40-60 s); refined over the corners they
// are within 0.5 ms (-0.39 and -0.23 ms; docs/RESULTS.md §10).
TEST(TdIcpRealBoardCli, TwentySecondWindowsRefinedWithinHalfAMillisecondOfTheFilter) {
  if (!fs::exists(kTdIcp)) GTEST_SKIP() << "tdvio_tdicp not built";
  const std::string d = testing::RepoDataPath("euroc_imu_april");
  for (const char* start : {"0", "40"}) {
    testing::TempDir tmp;
    const std::string out = tmp.File("out/calibration.yaml");
    const CliRun r = RunCommand(Q(kTdIcp) + " --dataset " + Q(d) + " --camchain " +
                                    Q(d + "/initial-camchain-imucam.yaml") + " --imu " +
                                    Q(d + "/imu.yaml") + " --start-s " + start +
                                    " --duration-s 20 --rotation-offset-deg 5 --out " + Q(out),
                                tmp.path());
    ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
    const std::string js = ReadText(tmp.File("out/tdicp.json"));
    EXPECT_NEAR(JsonNumber(js, "td_s"), 0.006e-3, 0.5e-3) << start << ": " << js;
    // The answer is the refinement's, not TD-ICP's own.
    EXPECT_EQ(JsonNumber(js, "td_s", "corner_refinement"), JsonNumber(js, "td_s")) << js;
    EXPECT_GT(std::abs(JsonNumber(js, "td_s") - JsonNumber(js, "tdicp_td_s")), 1e-5) << js;
    const CameraImuCalibration got = LoadKalibrCamchain(out);
    const CameraImuCalibration ref = LoadKalibrCamchain(d + "/reference-camchain-imucam.yaml");
    EXPECT_LT(so3::LogQuat(got.q_C_I.conjugate() * ref.q_C_I).norm() * kRadToDeg, 0.5) << start;
  }
}

TEST(TdIcpReplayCli, BootstrapOnTheRealBoardWritesItsBlockAndConverges) {
  if (!fs::exists(kReplay)) GTEST_SKIP() << "tdvio_replay not built";
  testing::TempDir tmp;
  const std::string d = testing::RepoDataPath("euroc_imu_april");
  const std::string camchain =
      std::string(TDVIO_SOURCE_DIR) + "/docs/results/tdicp/initial-camchain-10deg.yaml";
  const std::string out = tmp.File("replay");
  const CliRun r = RunCommand(
      Q(kReplay) + " --dataset " + Q(d) + " --camchain " + Q(camchain) + " --imu " +
          Q(d + "/imu.yaml") + " --config " + Q(std::string(TDVIO_SOURCE_DIR) + "/config/map_board.yaml") +
          " --mode map --landmark-frame board --init static --td-shift-ms 150"
          " --bootstrap tdicp --bootstrap-s 20 --quiet --out " + Q(out),
      tmp.path());
  ASSERT_TRUE(fs::exists(out + "/summary.json")) << r.err << r.out;
  const std::string js = ReadText(out + "/summary.json");
  ASSERT_NE(js.find("\"bootstrap\""), std::string::npos) << js;
  EXPECT_NEAR(JsonNumber(js, "td_s", "bootstrap"), -0.150, 2e-3);
  EXPECT_NEAR(JsonNumber(js, "rotation_change_deg", "bootstrap"), 10.0, 0.5);
  EXPECT_GT(JsonNumber(js, "iterations", "bootstrap"), 1.0);
  EXPECT_LT(JsonNumber(js, "wall_s", "bootstrap"), 5.0);
  EXPECT_GE(JsonNumber(js, "td_prior_sigma_s", "bootstrap"), 1e-3);
  EXPECT_NE(js.find("TD-ICP on the window [0, 20] s"), std::string::npos) << js;
  EXPECT_NE(r.out.find("bootstrap: td"), std::string::npos) << r.out;
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(JsonNumber(js, "td_s"), -0.150, 0.5e-3);
  // From there the filter never loses track (alone, it does: docs/RESULTS.md sec. 10).
  EXPECT_EQ(JsonNumber(js, "losses"), 0.0) << js;
}

}  // namespace
}  // namespace tdvio

// tdvio_tdicp --target-sensor wheel | pantilt on simulated runs written by the simulator
// (sim -> files -> tdvio_tdicp): the camera's delay to the encoder and the camera-encoder
// rotation recovered within the Monte Carlo's accuracy (docs/RESULTS.md sec. 10.5: max
// |error| ~1.1 ms), and the errors of bad encoder input.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tdvio/core/constants.h"
#include "tdvio/io/kalibr.h"
#include "io/temp_dir.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/sim_io.h"
#include "sim/simulator.h"
#include "test_support/run_command.h"

namespace tdvio {
namespace {

namespace fs = std::filesystem;
const std::string kTdIcp = testing::ToolPath("tdvio_tdicp");

// The quoted argument, with a space before it.
std::string Arg(const std::string& s) { return " " + testing::ShellQuote(s); }

struct Written {
  sim::SimulatedRun run;
  std::string data, guess;
};

// ks-<scenario> with the camera's td and the encoder's own clock offset, on disk, and a
// camchain whose T_cam_imu is the true camera-encoder rotation and td 0 (tdvio_tdicp turns it
// 5 deg off with --rotation-offset-deg 5).
Written Write(const testing::TempDir& tmp, const std::string& scenario, double td_s,
              double encoder_td_s, uint64_t seed) {
  Written w;
  sim::SimulationConfig c = sim::ScenarioConfig(scenario);
  c.time_offset.td0_s = td_s;
  c.encoder.td_s = encoder_td_s;
  w.run = sim::Simulate(c, seed);
  w.data = tmp.File(scenario);
  sim::WriteSimulatedRun(w.data, w.run);
  CameraImuCalibration guess = w.run.truth.calib;
  guess.q_C_I = w.run.truth.q_C_E;
  guess.td_s = 0.0;
  w.guess = tmp.File(scenario + "-guess.yaml");
  WriteKalibrCamchain(w.guess, guess);
  return w;
}

double AxisErrorDeg(const Eigen::Quaterniond& truth, const Eigen::Quaterniond& estimate) {
  const Eigen::Vector3d a = truth * Eigen::Vector3d::UnitZ(), b = estimate * Eigen::Vector3d::UnitZ();
  return std::acos(std::min(1.0, a.dot(b))) * kRadToDeg;
}

class TdIcpEncoderCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kTdIcp)) GTEST_SKIP() << "tdvio_tdicp not built";
  }
  testing::TempDir tmp_;
};

TEST_F(TdIcpEncoderCli, WheelRoundTripRecoversTheDelayToTheEncodersClock) {
  const Written w = Write(tmp_, "ks-wheel3", -0.040, 0.010, 21);
  const std::string out = tmp_.File("wheel/calibration.yaml");
  const testing::CliRun r = testing::RunCommand(
      testing::ShellQuote(kTdIcp) + " --dataset" + Arg(w.data) + " --camchain" + Arg(w.guess) +
          " --target-sensor wheel --rotation-offset-deg 5 --out" + Arg(out),
      tmp_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const CameraImuCalibration c = LoadKalibrCamchain(out);
  const double expected_td = w.run.truth.calib.td_s - w.run.truth.encoder.td_s;  // -50 ms
  EXPECT_NEAR(expected_td, -0.050, 1e-6);
  EXPECT_NEAR(c.td_s, expected_td, 1.5e-3);
  // Only the yaw axis's direction in the camera is observable from yaw.
  EXPECT_LT(AxisErrorDeg(w.run.truth.q_C_E, c.q_C_I), 0.3);
  EXPECT_NE(testing::ReadText(out).find("Target sensor: the wheel encoder"), std::string::npos);
  const std::string js = testing::ReadText(tmp_.File("wheel/tdicp.json"));
  EXPECT_NE(js.find("\"target_sensor\": \"wheel\""), std::string::npos) << js;
  EXPECT_NE(js.find("mav0/wheel0/data.csv"), std::string::npos);
  EXPECT_NEAR(testing::JsonNumber(js, "td_s"), c.td_s, 1e-9);
}

TEST_F(TdIcpEncoderCli, PanTiltRoundTripFromAGivenFileRecoversDelayAndRotation) {
  const Written w = Write(tmp_, "ks-pantilt2", 0.035, 0.0, 22);
  const std::string csv = tmp_.File("elsewhere.csv");
  fs::copy_file(w.data + "/mav0/pantilt0/data.csv", csv);
  fs::remove_all(w.data + "/mav0/pantilt0");  // --target-csv is what is read
  const std::string out = tmp_.File("pt/calibration.yaml");
  const testing::CliRun r = testing::RunCommand(
      testing::ShellQuote(kTdIcp) + " --dataset" + Arg(w.data) + " --camchain" + Arg(w.guess) +
          " --target-sensor pantilt --target-csv" + Arg(csv) +
          " --rotation-offset-deg 5 --variant interpolated --out" + Arg(out),
      tmp_.path());
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  const CameraImuCalibration c = LoadKalibrCamchain(out);
  EXPECT_NEAR(c.td_s, 0.035, 1.5e-3);
  EXPECT_LT(so3::LogQuat(w.run.truth.q_C_E.conjugate() * c.q_C_I).norm() * kRadToDeg, 0.3);
  EXPECT_LT((c.p_C_I - w.run.truth.calib.p_C_I).norm(), 1e-9);  // the input's translation
}

TEST_F(TdIcpEncoderCli, BadEncoderInputIsAnInputErrorNamingFileAndLine) {
  const Written w = Write(tmp_, "ks-wheel1", 0.0, 0.0, 23);
  const std::string common =
      testing::ShellQuote(kTdIcp) + " --dataset" + Arg(w.data) + " --camchain" + Arg(w.guess);
  // A time going backwards at line 5 of the file (header line 1, samples from line 2).
  std::string text = testing::ReadText(w.data + "/mav0/wheel0/data.csv");
  size_t pos = 0;
  for (int line = 0; line < 3; ++line) pos = text.find('\n', pos) + 1;  // start of line 4
  const size_t end4 = text.find('\n', pos);
  const std::string line4 = text.substr(pos, end4 - pos);
  const size_t end5 = text.find('\n', end4 + 1);
  text.replace(end4 + 1, end5 - end4 - 1, line4);  // line 5 repeats line 4's stamp
  const std::string bad = tmp_.Write("bad.csv", text);
  const std::string out = tmp_.File("bad/calibration.yaml");
  testing::CliRun r = testing::RunCommand(
      common + " --target-sensor wheel --target-csv" + Arg(bad) + " --out" + Arg(out), tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.csv:5: t_ns"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is not after the previous"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // A missing column: the wheel file read as a pan-tilt unit's.
  r = testing::RunCommand(common + " --target-sensor pantilt --target-csv" +
                              Arg(w.data + "/mav0/wheel0/data.csv") + " --out" + Arg(out),
                          tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("data.csv:2: expected 3 fields (t_ns,pan_rad,tilt_rad)"), std::string::npos)
      << r.err;
  // No file where the dataset should have it; an unknown sensor; a file for the IMU.
  r = testing::RunCommand(common + " --target-sensor pantilt --out " + Arg(out), tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("mav0/pantilt0/data.csv"), std::string::npos) << r.err;
  r = testing::RunCommand(common + " --target-sensor odometer --out " + Arg(out), tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("odometer"), std::string::npos) << r.err;
  r = testing::RunCommand(common + " --imu" + Arg(w.data + "/imu.yaml") + " --target-csv" + Arg(bad) +
                              " --out" + Arg(out),
                          tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--target-csv: only with"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  // An encoder's noise for the IMU target is refused, not ignored.
  r = testing::RunCommand(common + " --imu" + Arg(w.data + "/imu.yaml") +
                              " --encoder-sigma-mrad 2 --out" + Arg(out),
                          tmp_.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--encoder-sigma-mrad: only with"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace tdvio

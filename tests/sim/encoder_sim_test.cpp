// The simulated encoders on disk: ks-wheel / ks-pantilt scenarios write their CSV file and
// the encoder's truth; the encoder's clock offset; the config refuses motions the encoder
// cannot read.
#include "sim/encoder_sim.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "tdvio/core/error.h"
#include "io/encoder_csv.h"
#include "io/temp_dir.h"
#include "math/so3.h"
#include "sim/scenarios.h"
#include "sim/sim_config_yaml.h"
#include "sim/sim_io.h"
#include "sim/simulator.h"

namespace tdvio {
namespace sim {
namespace {

TEST(EncoderSim, WheelScenarioWritesItsFileAndTruth) {
  testing::TempDir tmp;
  SimulationConfig c = ScenarioConfig("ks-wheel2");
  ASSERT_EQ(c.encoder.kind, EncoderSimConfig::Kind::kWheel);
  c.time_offset.td0_s = -0.030;
  c.encoder.td_s = 0.012;
  const SimulatedRun run = Simulate(c, 3);
  WriteSimulatedRun(tmp.File("run"), run);
  const std::vector<EncoderSample> read = ReadEncoderCsv(tmp.File("run/mav0/wheel0/data.csv"), 1);
  ASSERT_EQ(read.size(), run.dataset.groundtruth.size());
  for (size_t i = 0; i < read.size(); ++i) {
    // Stamped in the encoder's clock: t_imu = t_enc + td_s.
    EXPECT_EQ(read[i].t_ns + 12000000, run.dataset.groundtruth[i].t_ns);
    EXPECT_EQ(read[i].angles_rad, run.encoder[i].angles_rad);
  }
  EXPECT_FALSE(std::filesystem::exists(tmp.File("run/mav0/pantilt0")));
  const SimTruth t = ReadTruthYaml(tmp.File("run/truth.yaml"));
  EXPECT_EQ(t.encoder.kind, EncoderSimConfig::Kind::kWheel);
  EXPECT_EQ(t.encoder.td_s, 0.012);
  EXPECT_EQ(t.encoder.sigma_rad, 1e-3);
  EXPECT_LT(so3::LogQuat(t.q_C_E.conjugate() * run.truth.q_C_E).norm(), 1e-12);
  // R_C_E = R_C_I R_Y_I^T: the encoder reads the body frame Y.
  const Eigen::Matrix3d R_C_Y = run.truth.calib.q_C_I.toRotationMatrix() * c.trajectory.R_Y_I.transpose();
  EXPECT_LT((t.q_C_E.toRotationMatrix() - R_C_Y).norm(), 1e-12);
  // The yaw it reads is the body frame's, within its noise.
  double worst = 0;
  for (size_t i = 0; i < read.size(); ++i) {
    const Eigen::Matrix3d R_G_Y =
        run.dataset.groundtruth[i].q_G_I.toRotationMatrix() * c.trajectory.R_Y_I.transpose();
    worst = std::max(worst, std::abs(read[i].angles_rad(0) - std::atan2(R_G_Y(1, 0), R_G_Y(0, 0))));
    EXPECT_NEAR(R_G_Y(2, 2), 1.0, 1e-12) << "the platform pitches or rolls at sample " << i;
  }
  EXPECT_GT(worst, 1e-4);  // noise was added
  EXPECT_LT(worst, 6e-3);  // 1 mrad sigma
  const YAML::Node truth = YAML::LoadFile(tmp.File("run/truth.yaml"));
  EXPECT_NEAR(truth["encoder"]["timeshift_cam_encoder"].as<double>(), -0.042, 1e-9);
  EXPECT_EQ(truth["encoder"]["file"].as<std::string>(), "mav0/wheel0/data.csv");
}

TEST(EncoderSim, PanTiltScenarioWritesTwoAnglesAndNoEncoderWritesNothing) {
  testing::TempDir tmp;
  const SimulatedRun pt = Simulate(ScenarioConfig("ks-pantilt1"), 4);
  WriteSimulatedRun(tmp.File("pt"), pt);
  const std::vector<EncoderSample> read = ReadEncoderCsv(tmp.File("pt/mav0/pantilt0/data.csv"), 2);
  ASSERT_EQ(read.size(), pt.dataset.groundtruth.size());
  double tilt_range = 0;
  for (const EncoderSample& s : read) tilt_range = std::max(tilt_range, std::abs(s.angles_rad(1)));
  EXPECT_GT(tilt_range, 0.05);  // the head tilts
  const SimulatedRun plain = Simulate(ScenarioConfig("ks-board1"), 4);
  EXPECT_TRUE(plain.encoder.empty());
  WriteSimulatedRun(tmp.File("plain"), plain);
  EXPECT_FALSE(std::filesystem::exists(tmp.File("plain/mav0/wheel0")));
  EXPECT_EQ(ReadTruthYaml(tmp.File("plain/truth.yaml")).encoder.kind, EncoderSimConfig::Kind::kNone);
}

TEST(EncoderSim, ConfigRefusesMotionTheEncoderCannotReadAndBadKeys) {
  SimulationConfig c = ScenarioConfig("ks-board1");  // pitches and rolls
  c.encoder.kind = EncoderSimConfig::Kind::kWheel;
  EXPECT_NE(c.validate().find("must not pitch or roll"), std::string::npos) << c.validate();
  c.encoder.kind = EncoderSimConfig::Kind::kPanTilt;
  EXPECT_NE(c.validate().find("must not roll"), std::string::npos) << c.validate();
  SimulationConfig w = ScenarioConfig("ks-wheel1");
  EXPECT_EQ(w.validate(), "");
  w.encoder.sigma_rad = std::nan("");
  EXPECT_NE(w.validate().find("encoder"), std::string::npos);
  SimulationConfig y = ScenarioConfig("ks-wheel1");
  ApplySimulationConfigYamlText("encoder: {td_s: 0.004, sigma_rad: 0.002}\n", "e.yaml", &y);
  EXPECT_EQ(y.encoder.td_s, 0.004);
  EXPECT_EQ(y.encoder.sigma_rad, 0.002);
  try {
    ApplySimulationConfigYamlText("encoder: {kind: odometer}\n", "e.yaml", &y);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("encoder.kind"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sim
}  // namespace tdvio

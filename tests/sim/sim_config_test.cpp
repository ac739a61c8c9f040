// Scenario names, validation, and the YAML loader / emitter of SimulationConfig.
#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "sim/scenarios.h"
#include "sim/sim_config_yaml.h"

namespace tdvio {
namespace sim {
namespace {

TEST(ScenarioTest, EveryScenarioIsValid) {
  for (const std::string& name : ScenarioNames()) {
    const SimulationConfig c = ScenarioConfig(name);
    EXPECT_EQ(c.name, name);
    EXPECT_EQ(c.validate(), "") << name;
  }
}

TEST(ScenarioTest, PaperParameters) {
  const SimulationConfig map = ScenarioConfig("lm-map");
  EXPECT_EQ(map.imu.rate_hz, 100.0);
  EXPECT_EQ(map.camera.rate_hz, 10.0);
  EXPECT_EQ(map.imu.noise.gyro_noise_density, 8.7e-4);
  EXPECT_EQ(map.imu.noise.accel_noise_density, 2e-3);
  EXPECT_EQ(map.imu.noise.gyro_random_walk, 2e-5);
  EXPECT_EQ(map.imu.noise.accel_random_walk, 3e-3);
  EXPECT_EQ(map.camera.pixel_noise_px, 1.0);
  EXPECT_EQ(map.landmarks.features_per_frame, 6);
  EXPECT_EQ(map.landmarks.spawn_min_depth_m, 5.0);
  EXPECT_EQ(map.landmarks.spawn_max_depth_m, 20.0);
  const SimulationConfig drift = ScenarioConfig("lm-drift");
  EXPECT_EQ(drift.time_offset.model, TimeOffsetConfig::Model::kLinear);
  EXPECT_NEAR(drift.time_offset.td0_s + drift.time_offset.rate_s_per_s * 500.0, 0.52, 1e-12);
  const SimulationConfig qs = ScenarioConfig("qs-vio");
  EXPECT_NEAR(qs.imu.noise.accel_noise_density, 0.01 * 0.1, 1e-15);
  EXPECT_NEAR(qs.imu.noise.gyro_noise_density, 0.001 * 0.1, 1e-15);
  EXPECT_EQ(ScenarioConfig("ks-board1").duration_s, 5.0);
  EXPECT_EQ(ScenarioConfig("ks-board2").duration_s, 6.0);
  EXPECT_EQ(ScenarioConfig("ks-board3").duration_s, 8.0);
}

TEST(ScenarioTest, UnknownNameListsKnownNames) {
  try {
    ScenarioConfig("lm-mapp");
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lm-mapp"), std::string::npos);
    for (const std::string& n : ScenarioNames()) EXPECT_NE(what.find(n), std::string::npos) << n;
  }
}

void ExpectSameConfig(const SimulationConfig& a, SimulationConfig b) {
  // T_cam_imu goes through a rotation matrix, exact only to the last bit of the quaternion.
  EXPECT_LT(a.camera.q_C_I.angularDistance(b.camera.q_C_I), 1e-15);
  b.camera.q_C_I = a.camera.q_C_I;
  // Everything else compared through the emitter, which prints every field exactly.
  EXPECT_EQ(SimulationConfigToYaml(a), SimulationConfigToYaml(b));
}

TEST(SimConfigYamlTest, RoundTripOfEveryScenario) {
  for (const std::string& name : ScenarioNames()) {
    const SimulationConfig c = ScenarioConfig(name);
    SimulationConfig d;  // defaults, then everything from the text
    d.name = name;
    ApplySimulationConfigYamlText(SimulationConfigToYaml(c), "dump.yaml", &d);
    ExpectSameConfig(c, d);
    EXPECT_EQ(d.trajectory.position_m[1].terms.size(), c.trajectory.position_m[1].terms.size());
    EXPECT_EQ(d.landmarks.layout, c.landmarks.layout);
    EXPECT_EQ(d.trajectory.yaw_follows_velocity, c.trajectory.yaw_follows_velocity);
  }
}

TEST(SimConfigYamlTest, PartialOverride) {
  SimulationConfig c = ScenarioConfig("qs-vio");
  ApplySimulationConfigYamlText(
      "scenario: qs-vio\n"
      "duration_s: 12.5\n"
      "time_offset: {td0_s: 0.005}\n"
      "camera: {pixel_noise_px: 0.25}\n"
      "trajectory:\n  position_m:\n    x: {terms: [[1.0, 0.2, 0.0]]}\n",
      "override.yaml", &c);
  EXPECT_EQ(c.duration_s, 12.5);
  EXPECT_EQ(c.time_offset.td0_s, 0.005);
  EXPECT_EQ(c.camera.pixel_noise_px, 0.25);
  ASSERT_EQ(c.trajectory.position_m[0].terms.size(), 1u);
  EXPECT_EQ(c.trajectory.position_m[0].terms[0].amplitude, 1.0);
  EXPECT_EQ(c.camera.rate_hz, 10.0);  // untouched
}

std::string ErrorOf(const std::string& text, const std::string& scenario = "lm-map") {
  SimulationConfig c = ScenarioConfig(scenario);
  try {
    ApplySimulationConfigYamlText(text, "file.yaml", &c);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SimConfigYamlTest, ErrorsNameFileAndKey) {
  std::string e = ErrorOf("camera: {pixel_noise: 1}\n");
  EXPECT_NE(e.find("file.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("camera.pixel_noise"), std::string::npos) << e;
  e = ErrorOf("durationn_s: 3\n");
  EXPECT_NE(e.find("durationn_s"), std::string::npos) << e;
  e = ErrorOf("trajectory: {yaw_rad: {terms: [[1, 2]]}}\n");
  EXPECT_NE(e.find("trajectory.yaw_rad.terms"), std::string::npos) << e;
  e = ErrorOf("imu: {rate_hz: fast}\n");
  EXPECT_NE(e.find("imu.rate_hz"), std::string::npos) << e;
  e = ErrorOf("scenario: lm-room\n");
  EXPECT_NE(e.find("scenario"), std::string::npos) << e;
  e = ErrorOf("imu: {internal_rate_hz: 250}\n");  // not a multiple of 100 Hz
  EXPECT_NE(e.find("internal_rate_hz"), std::string::npos) << e;
  e = ErrorOf("time_offset: {model: wobbly}\n");
  EXPECT_NE(e.find("time_offset.model"), std::string::npos) << e;
  EXPECT_EQ(ErrorOf("imu: {output: decimate}\n"), "");
}

TEST(SimConfigTest, ValidateCatchesBadValues) {
  SimulationConfig c = ScenarioConfig("lm-room");
  EXPECT_EQ(c.validate(), "");
  SimulationConfig d = c;
  d.trajectory.position_m[0].terms.clear();
  d.trajectory.position_m[1].terms.clear();  // standing still: no heading
  EXPECT_NE(d.validate().find("yaw_follows_velocity"), std::string::npos);
  d = c;
  d.trajectory.pitch_rad.offset = 1.5;
  EXPECT_NE(d.validate().find("pitch"), std::string::npos);
  d = c;
  d.camera.timestamp_jitter_s = 0.05;
  EXPECT_NE(d.validate().find("jitter"), std::string::npos);
  d = ScenarioConfig("ks-board1");
  d.landmarks.features_per_frame = 10;
  EXPECT_NE(d.validate().find("board"), std::string::npos);
}

}  // namespace
}  // namespace sim
}  // namespace tdvio

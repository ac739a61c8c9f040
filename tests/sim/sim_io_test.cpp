// Every scenario simulates, is written to disk and reads back equal (dataset and truth).
#include <gtest/gtest.h>

#include <filesystem>

#include "tdvio/io/dataset.h"
#include "tdvio/io/kalibr.h"
#include "sim/scenarios.h"
#include "sim/sim_io.h"
#include "sim/simulator.h"

namespace tdvio {
namespace sim {
namespace {

std::string TempDir(const std::string& name) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("tdvio_sim_io_test_" + name)).string();
  std::filesystem::remove_all(dir);
  return dir;
}

void ExpectSameDataset(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu[k].t_ns, b.imu[k].t_ns);
    ASSERT_EQ(a.imu[k].w_I_rad_s, b.imu[k].w_I_rad_s);
    ASSERT_EQ(a.imu[k].a_I_mps2, b.imu[k].a_I_mps2);
  }
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t f = 0; f < a.frames.size(); ++f) {
    ASSERT_EQ(a.frames[f].t_ns, b.frames[f].t_ns);
    ASSERT_EQ(a.frames[f].features.size(), b.frames[f].features.size()) << "frame " << f;
    for (size_t i = 0; i < a.frames[f].features.size(); ++i) {
      ASSERT_EQ(a.frames[f].features[i].feature_id, b.frames[f].features[i].feature_id);
      ASSERT_EQ(a.frames[f].features[i].uv_px, b.frames[f].features[i].uv_px);
    }
  }
  ASSERT_EQ(a.landmarks.size(), b.landmarks.size());
  for (size_t i = 0; i < a.landmarks.size(); ++i) {
    ASSERT_EQ(a.landmarks[i].id, b.landmarks[i].id);
    ASSERT_EQ(a.landmarks[i].p_m, b.landmarks[i].p_m);
  }
  ASSERT_EQ(a.groundtruth.size(), b.groundtruth.size());
  for (size_t k = 0; k < a.groundtruth.size(); ++k) {
    const GroundTruthSample &x = a.groundtruth[k], &y = b.groundtruth[k];
    ASSERT_EQ(x.t_ns, y.t_ns);
    ASSERT_EQ(x.p_G_I, y.p_G_I);
    ASSERT_EQ(x.q_G_I.coeffs(), y.q_G_I.coeffs());
    ASSERT_TRUE(y.has_velocity && y.has_biases);
    ASSERT_EQ(x.v_G_I, y.v_G_I);
    ASSERT_EQ(x.bg_rad_s, y.bg_rad_s);
    ASSERT_EQ(x.ba_mps2, y.ba_mps2);
  }
}

class ScenarioRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioRoundTrip, WritesAndReadsBack) {
  const std::string name = GetParam();
  const SimulationConfig config = ScenarioConfig(name);
  const SimulatedRun run = Simulate(config, 2024);
  ASSERT_FALSE(run.dataset.imu.empty());
  ASSERT_FALSE(run.dataset.frames.empty());
  ASSERT_FALSE(run.dataset.landmarks.empty());
  EXPECT_EQ(run.truth.frame_td_s.size(), run.dataset.frames.size());

  const std::string dir = TempDir(name);
  WriteSimulatedRun(dir, run);
  const Dataset back = ReadDataset(dir);
  EXPECT_EQ(back.report.total_skipped(), 0) << (back.report.messages.empty() ? "" : back.report.messages[0]);
  ExpectSameDataset(run.dataset, back);

  const SimTruth t = ReadTruthYaml(dir + "/truth.yaml");
  EXPECT_EQ(t.scenario, name);
  EXPECT_EQ(t.calib.td_s, run.truth.calib.td_s);
  EXPECT_LT((t.calib.T_C_I().matrix() - run.truth.calib.T_C_I().matrix()).norm(), 1e-14);
  EXPECT_EQ(t.calib.intrinsics.fu_px, run.truth.calib.intrinsics.fu_px);
  EXPECT_EQ(t.calib.intrinsics.distortion_coeffs, run.truth.calib.intrinsics.distortion_coeffs);
  EXPECT_EQ(t.calib.intrinsics.width_px, run.truth.calib.intrinsics.width_px);
  EXPECT_EQ(t.noise.gyro_noise_density, run.truth.noise.gyro_noise_density);
  EXPECT_EQ(t.noise.accel_random_walk, run.truth.noise.accel_random_walk);
  EXPECT_EQ(t.noise.rate_hz, run.truth.noise.rate_hz);
  EXPECT_EQ(t.frame_td_s, run.truth.frame_td_s);
  EXPECT_EQ(t.bg0_rad_s, run.truth.bg0_rad_s);
  EXPECT_EQ(t.ba0_mps2, run.truth.ba0_mps2);
  EXPECT_EQ(t.landmark_frame, run.truth.landmark_frame);
  EXPECT_LT((t.T_G_B.matrix() - run.truth.T_G_B.matrix()).norm(), 1e-14);
  EXPECT_EQ(t.t0_ns, run.truth.t0_ns);
  EXPECT_EQ(t.td_model.model, run.truth.td_model.model);
  EXPECT_EQ(t.td_model.rate_s_per_s, run.truth.td_model.rate_s_per_s);
  EXPECT_EQ(t.pixel_noise_px, run.truth.pixel_noise_px);

  // The Kalibr files are readable by the project's Kalibr loaders.
  const KalibrCamchainEntry cam = ReadKalibrCamchainEntry(dir + "/camchain-imucam.yaml");
  EXPECT_TRUE(cam.has_T_cam_imu);
  EXPECT_EQ(cam.calib.td_s, run.truth.calib.td_s);
  EXPECT_LT((cam.calib.T_C_I().matrix() - run.truth.calib.T_C_I().matrix()).norm(), 1e-14);
  const ImuNoise noise = LoadKalibrImu(dir + "/imu.yaml");
  EXPECT_EQ(noise.accel_noise_density, run.truth.noise.accel_noise_density);
  EXPECT_EQ(noise.rate_hz, run.truth.noise.rate_hz);
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(AllScenarios, ScenarioRoundTrip, ::testing::ValuesIn(ScenarioNames()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string s = info.param;
                           for (char& c : s) if (c == '-') c = '_';
                           return s;
                         });

TEST(SimIoTest, MissingTruthKeyNamesFileAndKey) {
  const std::string dir = TempDir("bad");
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/truth.yaml";
  {
    SimulatedRun run = Simulate(ScenarioConfig("ks-board1"), 1);
    std::string text = TruthToYaml(run.truth);
    const size_t at = text.find("t0_ns");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, 5, "t1_ns");
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
  }
  try {
    ReadTruthYaml(path);
    FAIL() << "expected InputError";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("t0_ns"), std::string::npos) << what;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sim
}  // namespace tdvio

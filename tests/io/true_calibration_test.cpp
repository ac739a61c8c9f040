#include "tdvio/io/true_calibration.h"

#include <gtest/gtest.h>

#include "tdvio/core/error.h"
#include "io/temp_dir.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

const char* kT =
    "  - [0.014865542982, 0.999557249008, -0.025774436697, 0.065222909536]\n"
    "  - [-0.999880929698, 0.014967213325, 0.003756188358, -0.020706385493]\n"
    "  - [0.004140296794, 0.025715529948, 0.999660727178, -0.008054602460]\n"
    "  - [0.0, 0.0, 0.0, 1.0]\n";

TEST(LoadTrueCalibration, MinimalTopLevelTruth) {
  testing::TempDir dir;
  const std::string p =
      dir.Write("truth.yaml", std::string("timeshift_cam_imu: 0.025\nT_cam_imu:\n") + kT);
  const CameraImuCalibration c = LoadTrueCalibration(p);
  EXPECT_DOUBLE_EQ(c.td_s, 0.025);
  EXPECT_NEAR(c.p_C_I.x(), 0.065222909536, 1e-12);
}

TEST(LoadTrueCalibration, KalibrCamchain) {
  testing::TempDir dir;
  // Indent the rows under cam0.
  std::string text = "cam0:\n  camera_model: pinhole\n  intrinsics: [458.654, 457.296, 367.215, "
                     "248.375]\n  distortion_model: radtan\n  distortion_coeffs: [-0.28, 0.07, "
                     "0.0002, 0.00002]\n  resolution: [752, 480]\n  timeshift_cam_imu: -0.01\n"
                     "  T_cam_imu:\n";
  for (const char* row : {"  - [0.014865542982, 0.999557249008, -0.025774436697, 0.065222909536]\n",
                          "  - [-0.999880929698, 0.014967213325, 0.003756188358, -0.020706385493]\n",
                          "  - [0.004140296794, 0.025715529948, 0.999660727178, -0.008054602460]\n",
                          "  - [0.0, 0.0, 0.0, 1.0]\n"}) {
    text += std::string("  ") + row;
  }
  const std::string q = dir.Write("camchain2.yaml", text);
  const CameraImuCalibration c = LoadTrueCalibration(q);
  EXPECT_DOUBLE_EQ(c.td_s, -0.01);
  EXPECT_NEAR(c.p_C_I.y(), -0.020706385493, 1e-12);
  EXPECT_DOUBLE_EQ(c.intrinsics.fu_px, 458.654);
}

TEST(LoadTrueCalibration, MissingKeyNamesFileAndKey) {
  testing::TempDir dir;
  const std::string p = dir.Write("bad.yaml", "timeshift_cam_imu: 0.025\n");
  try {
    LoadTrueCalibration(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("T_cam_imu"), std::string::npos) << e.what();
  }
}

TEST(LoadTrueCalibration, SharedOpenVinsTruth) {
  TDVIO_SHARED_DATA_OR_RETURN(p, "openvins_sim_corridor_td25/truth.yaml");
  const CameraImuCalibration c = LoadTrueCalibration(p);
  EXPECT_DOUBLE_EQ(c.td_s, 0.025);
}

}  // namespace
}  // namespace tdvio

// Tests of the Kalibr (camchain, imu, aprilgrid) and EuRoC sensor.yaml loaders: the real
// files (data/euroc_imu_april and the shared data), a camchain write/read round trip with
// sigmas, the AprilGrid corner layout against euroc_imu_april/landmarks.csv, and bad files
// written to a temporary folder.
#include "tdvio/io/kalibr.h"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "tdvio/core/error.h"
#include "tdvio/io/dataset.h"
#include "tdvio/io/euroc_sensor.h"
#include "io/csv.h"
#include "io/temp_dir.h"
#include "test_support/shared_data.h"

namespace tdvio {
namespace {

using testing::TempDir;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

#define EXPECT_CONTAINS(haystack, needle)                                     \
  do {                                                                        \
    const std::string h_ = (haystack);                                        \
    EXPECT_NE(h_.find(needle), std::string::npos) << "'" << (needle) << "' not in: " << h_; \
  } while (0)

/// T_cam_imu of euroc_imu_april/reference-camchain-imucam.yaml.
Eigen::Matrix4d ReferenceTCamImu() {
  Eigen::Matrix4d m;
  m << 0.014865542982, 0.999557249008, -0.025774436697, 0.065222909536,  //
      -0.999880929699, 0.014967213325, 0.003756188358, -0.020706385493,  //
      0.004140296794, 0.025715529948, 0.999660727178, -0.008054602460,   //
      0, 0, 0, 1;
  return m;
}

const char* kCamchain = R"(cam0:
  camera_model: pinhole
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
  T_cam_imu:
  - [1, 0, 0, 0.1]
  - [0, 1, 0, 0.2]
  - [0, 0, 1, 0.3]
  - [0, 0, 0, 1]
  timeshift_cam_imu: 0.0125
)";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t p = s.find(from);
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

// ---- real files: data/euroc_imu_april and the shared data ---------------------------

TEST(KalibrCamchain, ReferenceCamchainOfEurocImuApril) {
  const std::string path = testing::RepoDataPath("euroc_imu_april/reference-camchain-imucam.yaml");
  bool has_T = false;
  const CameraImuCalibration c = LoadKalibrCamchain(path, "cam0", &has_T);
  EXPECT_TRUE(has_T);
  EXPECT_EQ(c.intrinsics.fu_px, 458.654);
  EXPECT_EQ(c.intrinsics.fv_px, 457.296);
  EXPECT_EQ(c.intrinsics.cu_px, 367.215);
  EXPECT_EQ(c.intrinsics.cv_px, 248.375);
  EXPECT_EQ(c.intrinsics.distortion, DistortionModel::kRadtan);
  EXPECT_EQ(c.intrinsics.distortion_coeffs[3], 1.76187114e-05);
  EXPECT_EQ(c.intrinsics.width_px, 752);
  EXPECT_EQ(c.intrinsics.height_px, 480);
  EXPECT_EQ(c.td_s, 0.0);
  EXPECT_LT((c.T_C_I().matrix() - ReferenceTCamImu()).cwiseAbs().maxCoeff(), 1e-11);
}

TEST(KalibrCamchain, IntrinsicsOnlyFilesHaveNoExtrinsics) {
  auto expect_intrinsics_only = [](const std::string& path) {
    const KalibrCamchainEntry e = ReadKalibrCamchainEntry(path);
    EXPECT_FALSE(e.has_T_cam_imu) << path;
    EXPECT_FALSE(e.has_timeshift) << path;
    EXPECT_FALSE(e.sigmas.has_value()) << path;
    EXPECT_TRUE(e.calib.T_C_I().isApprox(Eigen::Isometry3d::Identity())) << path;
    EXPECT_EQ(e.calib.intrinsics.fu_px, 458.654) << path;
    EXPECT_EQ(e.calib.intrinsics.distortion_coeffs[0], -0.28340811) << path;
  };
  expect_intrinsics_only(testing::RepoDataPath("euroc_imu_april/camera-intrinsics.yaml"));
  for (const char* d : {"euroc_v1_01_tracks", "openvins_sim_corridor_td25"}) {
    TDVIO_SHARED_DATA_OR_RETURN(path, std::string(d) + "/camera-intrinsics.yaml");
    expect_intrinsics_only(path);
  }
}

TEST(KalibrImu, SharedImuFiles) {
  const ImuNoise a = LoadKalibrImu(testing::RepoDataPath("euroc_imu_april/imu.yaml"));
  EXPECT_EQ(a.accel_noise_density, 2.0e-3);
  EXPECT_EQ(a.accel_random_walk, 3.0e-3);
  EXPECT_EQ(a.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(a.gyro_random_walk, 1.9393e-05);
  EXPECT_EQ(a.rate_hz, 200.0);
  TDVIO_SHARED_DATA_OR_RETURN(sim, "openvins_sim_corridor_td25/imu.yaml");
  const ImuNoise s = LoadKalibrImu(sim);
  EXPECT_EQ(s.rate_hz, 400.0);
  EXPECT_EQ(s.gyro_noise_density, 0.00016968);
}

TEST(KalibrImu, NestedUnderImu0) {
  TempDir tmp;
  const std::string p = tmp.Write("imu.yaml",
                                  "imu0:\n  update_rate: 100\n  accelerometer_noise_density: 0.1\n"
                                  "  accelerometer_random_walk: 0.2\n"
                                  "  gyroscope_noise_density: 0.3\n  gyroscope_random_walk: 0.4\n");
  const ImuNoise n = LoadKalibrImu(p);
  EXPECT_EQ(n.rate_hz, 100.0);
  EXPECT_EQ(n.gyro_random_walk, 0.4);
}

TEST(AprilGrid, WriteReadRoundTrip) {
  TempDir tmp;
  AprilGridTarget g;
  g.tag_rows = 4;
  g.tag_cols = 7;
  g.tag_size_m = 0.0234567891234;
  g.tag_spacing_ratio = 0.25;
  const std::string path = tmp.File("grid.yaml");
  WriteKalibrAprilGrid(path, g);
  const AprilGridTarget r = LoadAprilGrid(path);
  EXPECT_EQ(r.tag_rows, 4);
  EXPECT_EQ(r.tag_cols, 7);
  EXPECT_EQ(r.tag_size_m, g.tag_size_m);
  EXPECT_EQ(r.tag_spacing_ratio, 0.25);
  EXPECT_EQ(r.tag_family, "tag36h11");
  g.tag_rows = 0;
  EXPECT_THROW(WriteKalibrAprilGrid(tmp.File("bad.yaml"), g), InputError);
}

TEST(AprilGrid, CornersMatchLandmarksCsvOfEurocImuApril) {
  const std::string grid_path = testing::RepoDataPath("euroc_imu_april/aprilgrid.yaml");
  const AprilGridTarget g = LoadAprilGrid(grid_path);
  EXPECT_EQ(g.tag_rows, 6);
  EXPECT_EQ(g.tag_cols, 6);
  EXPECT_EQ(g.tag_size_m, 0.088);
  EXPECT_EQ(g.tag_spacing_ratio, 0.3);
  EXPECT_EQ(g.tag_family, "tag36h11");
  const std::vector<Landmark> corners = g.CornerLandmarks();
  const Dataset d = ReadDataset(testing::RepoDataPath("euroc_imu_april"));
  ASSERT_EQ(corners.size(), d.landmarks.size());
  ASSERT_EQ(corners.size(), 144u);
  for (size_t i = 0; i < corners.size(); ++i) {
    EXPECT_EQ(corners[i].id, d.landmarks[i].id);
    // landmarks.csv is printed with 6 decimals.
    EXPECT_LE((corners[i].p_m - d.landmarks[i].p_m).cwiseAbs().maxCoeff(), 5e-7)
        << "corner id " << corners[i].id << ": " << corners[i].p_m.transpose() << " vs "
        << d.landmarks[i].p_m.transpose();
  }
  // Tag 7 = row 1, column 1; its corner 2 is at (pitch + s, pitch + s).
  EXPECT_NEAR(g.Corner(7, 2).x(), 0.1144 + 0.088, 1e-15);
  EXPECT_NEAR(g.Corner(7, 2).y(), 0.1144 + 0.088, 1e-15);
}

TEST(EurocSensor, CameraSensorYamlIsTheInverseOfTheReferenceCamchain) {
  TDVIO_SHARED_DATA_OR_RETURN(cam, "euroc_v1_01_micro/mav0/cam0/sensor.yaml");
  TDVIO_SHARED_DATA_OR_RETURN(imu, "euroc_v1_01_micro/mav0/imu0/sensor.yaml");
  for (const std::string& imu_path : {std::string(), imu}) {
    const CameraImuCalibration c = LoadEurocCameraSensor(cam, imu_path);
    EXPECT_EQ(c.intrinsics.distortion, DistortionModel::kRadtan);
    EXPECT_EQ(c.intrinsics.fu_px, 458.654);
    EXPECT_EQ(c.intrinsics.distortion_coeffs[1], 0.07395907);
    EXPECT_EQ(c.intrinsics.width_px, 752);
    EXPECT_EQ(c.td_s, 0.0);
    // The reference camchain was printed with 12 decimals from the inverse of T_BS.
    EXPECT_LT((c.T_C_I().matrix() - ReferenceTCamImu()).cwiseAbs().maxCoeff(), 2e-12);
  }
  const Eigen::Isometry3d T_body_cam = LoadEurocSensorExtrinsics(cam);
  EXPECT_EQ(T_body_cam.translation().x(), -0.0216401454975);
  const ImuNoise n = LoadEurocImuSensor(imu);
  EXPECT_EQ(n.rate_hz, 200.0);
  EXPECT_EQ(n.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(n.accel_random_walk, 3.0e-3);
  EXPECT_CONTAINS(ErrorOf([&] { LoadEurocImuSensor(cam); }), cam + ": key 'sensor_type'");
}

// ---- write / read -------------------------------------------------------------------

TEST(KalibrCamchain, WriteThenLoadRoundTripWithSigmas) {
  CameraImuCalibration c;
  c.intrinsics.fu_px = 458.654;
  c.intrinsics.fv_px = 457.296;
  c.intrinsics.cu_px = 367.215;
  c.intrinsics.cv_px = 248.375;
  c.intrinsics.distortion = DistortionModel::kEquidistant;
  c.intrinsics.distortion_coeffs << -0.01, 1e-5, 0.1 / 3, 2.0;
  c.intrinsics.width_px = 752;
  c.intrinsics.height_px = 480;
  c.q_C_I = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, -2, 0.5).normalized()));
  c.p_C_I = Eigen::Vector3d(0.065222909536, -0.020706385493, 1.0 / 3.0);
  c.td_s = 0.025 + 1e-9 / 7;
  CameraImuSigmas s;
  s.td_sigma_s = 1.0e-5;
  s.rot_sigma_rad = Eigen::Vector3d(1e-3, 2e-3, 3e-3);
  s.trans_sigma_m = Eigen::Vector3d(0.01, 0.02, 1.0 / 30.0);
  TempDir tmp;
  const std::string path = tmp.File("camchain-imucam.yaml");
  WriteKalibrCamchain(path, c, s);
  const KalibrCamchainEntry e = ReadKalibrCamchainEntry(path);
  EXPECT_TRUE(e.has_T_cam_imu);
  EXPECT_TRUE(e.has_timeshift);
  EXPECT_EQ(e.calib.td_s, c.td_s);  // bit-exact
  EXPECT_EQ(e.calib.intrinsics.fu_px, c.intrinsics.fu_px);
  EXPECT_EQ(e.calib.intrinsics.distortion, DistortionModel::kEquidistant);
  EXPECT_EQ(e.calib.intrinsics.distortion_coeffs, c.intrinsics.distortion_coeffs);
  EXPECT_EQ(e.calib.intrinsics.width_px, 752);
  EXPECT_EQ(e.calib.p_C_I, c.p_C_I);  // translation is printed exactly
  EXPECT_LT(e.calib.q_C_I.angularDistance(c.q_C_I), 1e-15);
  ASSERT_TRUE(e.sigmas.has_value());
  EXPECT_EQ(e.sigmas->td_sigma_s, s.td_sigma_s);
  EXPECT_EQ(e.sigmas->rot_sigma_rad, s.rot_sigma_rad);
  EXPECT_EQ(e.sigmas->trans_sigma_m, s.trans_sigma_m);

  // Kalibr's keys are there, and every float has a '.' (PyYAML reads "1e-05" as a string).
  const std::string text = csv::ReadFileToString(path);
  for (const char* key : {"camera_model: pinhole", "intrinsics:", "distortion_model: equidistant",
                          "distortion_coeffs:", "resolution: [752, 480]", "T_cam_imu:",
                          "timeshift_cam_imu:", "T_cam_imu_sigma:", "timeshift_cam_imu_sigma:"}) {
    EXPECT_CONTAINS(text, key);
  }
  EXPECT_CONTAINS(text, "1.0e-05");
  EXPECT_EQ(text.find(" 1e-05"), std::string::npos);

  // Without sigmas: none read back.
  WriteKalibrCamchain(path, c);
  EXPECT_FALSE(ReadKalibrCamchainEntry(path).sigmas.has_value());
  EXPECT_EQ(LoadKalibrCamchain(path).td_s, c.td_s);

  // Invalid calibration is refused.
  CameraImuCalibration bad = c;
  bad.intrinsics.fu_px = -1;
  EXPECT_CONTAINS(ErrorOf([&] { WriteKalibrCamchain(path, bad); }), path);
}

// ---- bad files ----------------------------------------------------------------------

TEST(KalibrCamchainBadInput, EachErrorNamesFileAndKey) {
  TempDir tmp;
  auto load = [&](const std::string& text) {
    const std::string p = tmp.Write("camchain.yaml", text);
    return ErrorOf([&] { LoadKalibrCamchain(p); });
  };
  const std::string file = tmp.File("camchain.yaml");
  EXPECT_EQ(load(Replace(kCamchain, "pinhole", "omni")),
            file + ": key 'cam0.camera_model': expected 'pinhole', got 'omni'");
  EXPECT_EQ(load(Replace(kCamchain, "distortion_model: radtan", "distortion_model: fov")),
            file + ": key 'cam0.distortion_model': expected one of radtan, equidistant, none, "
                   "got 'fov'");
  EXPECT_EQ(load(Replace(kCamchain, "[458.654, 457.296, 367.215, 248.375]", "[458.654, 457.296, 367.215]")),
            file + ": key 'cam0.intrinsics': expected a sequence of 4 numbers, got a sequence of 3");
  EXPECT_EQ(load(Replace(kCamchain, "458.654", ".nan")),
            file + ": key 'cam0.intrinsics[0]': expected a finite number, got '.nan'");
  EXPECT_EQ(load(Replace(kCamchain, "resolution: [752, 480]", "resolution: 752")),
            file + ": key 'cam0.resolution': expected a sequence of 2 integers, got '752'");
  EXPECT_EQ(load(Replace(kCamchain, "  resolution: [752, 480]\n", "")),
            file + ": key 'cam0.resolution': expected a sequence of 2 integers, got nothing (the "
                   "key is missing)");
  EXPECT_EQ(load(Replace(kCamchain, "timeshift_cam_imu: 0.0125", "timeshift_cam_imu: soon")),
            file + ": key 'cam0.timeshift_cam_imu': expected a number, got 'soon'");
  EXPECT_EQ(load(Replace(kCamchain, "- [0, 1, 0, 0.2]", "- [0, 1, 0]")),
            file + ": key 'cam0.T_cam_imu[1]': expected a row of 4 numbers, got a sequence of 3");
  EXPECT_CONTAINS(load(Replace(kCamchain, "- [1, 0, 0, 0.1]", "- [1.1, 0, 0, 0.1]")),
                  file + ": key 'cam0.T_cam_imu': expected a rigid transform");
  EXPECT_CONTAINS(load(Replace(kCamchain, "458.654", "-458.654")),
                  file + ": camera 'cam0': focal lengths must be finite and positive");
  EXPECT_EQ(ErrorOf([&] { LoadKalibrCamchain(tmp.Write("c.yaml", kCamchain), "cam1"); }),
            tmp.File("c.yaml") + ": key 'cam1': expected a map, got nothing (the key is missing)");
  EXPECT_CONTAINS(ErrorOf([&] { LoadKalibrCamchain(tmp.File("absent.yaml")); }),
                  tmp.File("absent.yaml") + ": cannot open");
  // A good file loads, with the values written.
  tmp.Write("camchain.yaml", kCamchain);
  const CameraImuCalibration c = LoadKalibrCamchain(file);
  EXPECT_EQ(c.td_s, 0.0125);
  EXPECT_EQ(c.p_C_I, Eigen::Vector3d(0.1, 0.2, 0.3));
}

TEST(KalibrCamchainBadInput, DistortionNoneMayOmitCoefficients) {
  TempDir tmp;
  std::string text = Replace(kCamchain, "distortion_model: radtan", "distortion_model: none");
  text = Replace(text, "  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n", "");
  const CameraImuCalibration c = LoadKalibrCamchain(tmp.Write("c.yaml", text));
  EXPECT_EQ(c.intrinsics.distortion, DistortionModel::kNone);
  EXPECT_EQ(c.intrinsics.distortion_coeffs, Eigen::Vector4d::Zero());
  // But radtan may not.
  const std::string radtan = Replace(kCamchain, "  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n", "");
  EXPECT_CONTAINS(ErrorOf([&] { LoadKalibrCamchain(tmp.Write("d.yaml", radtan)); }),
                  "key 'cam0.distortion_coeffs': expected a sequence of 4 numbers, got nothing");
}

TEST(KalibrImuBadInput, MissingAndWrongKeys) {
  TempDir tmp;
  const std::string good =
      "update_rate: 200.0\naccelerometer_noise_density: 2.0e-3\naccelerometer_random_walk: 3.0e-3\n"
      "gyroscope_noise_density: 1.6968e-04\ngyroscope_random_walk: 1.9393e-05\n";
  const std::string p = tmp.Write("imu.yaml", Replace(good, "update_rate: 200.0\n", ""));
  EXPECT_EQ(ErrorOf([&] { LoadKalibrImu(p); }),
            p + ": key 'update_rate': expected a number, got nothing (the key is missing)");
  const std::string q = tmp.Write("imu2.yaml", Replace(good, "2.0e-3", "[1, 2]"));
  EXPECT_EQ(ErrorOf([&] { LoadKalibrImu(q); }),
            q + ": key 'accelerometer_noise_density': expected a number, got a sequence of 2");
  const std::string r = tmp.Write("imu3.yaml", Replace(good, "1.9393e-05", "-1.0"));
  EXPECT_CONTAINS(ErrorOf([&] { LoadKalibrImu(r); }),
                  r + ": gyroscope_random_walk must be finite and positive");
}

TEST(AprilGridBadInput, WrongTypeAndValues) {
  TempDir tmp;
  const std::string good =
      "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n";
  const std::string a = tmp.Write("a.yaml", Replace(good, "'aprilgrid'", "'checkerboard'"));
  EXPECT_EQ(ErrorOf([&] { LoadAprilGrid(a); }),
            a + ": key 'target_type': expected 'aprilgrid', got 'checkerboard'");
  const std::string b = tmp.Write("b.yaml", Replace(good, "tagCols: 6", "tagCols: 6.5"));
  EXPECT_EQ(ErrorOf([&] { LoadAprilGrid(b); }),
            b + ": key 'tagCols': expected an integer, got '6.5'");
  const std::string c = tmp.Write("c.yaml", Replace(good, "tagSize: 0.088", "tagSize: -0.088"));
  EXPECT_CONTAINS(ErrorOf([&] { LoadAprilGrid(c); }), c + ": tag size must be finite and positive");
  const std::string d = tmp.Write("d.yaml", Replace(good, "tagRows: 6\n", ""));
  EXPECT_EQ(ErrorOf([&] { LoadAprilGrid(d); }),
            d + ": key 'tagRows': expected an integer, got nothing (the key is missing)");
  const std::string e = tmp.Write("e.yaml", good + "tagFamily: tag25h9\n");
  EXPECT_EQ(LoadAprilGrid(e).tag_family, "tag25h9");
  AprilGridTarget invalid;
  EXPECT_TRUE(invalid.CornerLandmarks().empty());
  EXPECT_FALSE(invalid.validate().empty());
}

TEST(EurocSensorBadInput, WrongModelAndTransform) {
  TempDir tmp;
  const std::string good =
      "%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n"
      "resolution: [752, 480]\ncamera_model: pinhole\nintrinsics: [458.654, 457.296, 367.215, 248.375]\n"
      "distortion_model: radial-tangential\ndistortion_coefficients: [-0.28, 0.07, 0.0001, 1e-05]\n";
  const CameraImuCalibration ok = LoadEurocCameraSensor(tmp.Write("ok.yaml", good));
  EXPECT_EQ(ok.intrinsics.distortion_coeffs[3], 1e-05);
  const std::string a = tmp.Write("a.yaml", Replace(good, "radial-tangential", "kannala"));
  EXPECT_EQ(ErrorOf([&] { LoadEurocCameraSensor(a); }),
            a + ": key 'distortion_model': expected one of radial-tangential, equidistant, none, "
                "got 'kannala'");
  const std::string b = tmp.Write("b.yaml", Replace(good, "  cols: 4", "  cols: 3"));
  EXPECT_EQ(ErrorOf([&] { LoadEurocCameraSensor(b); }),
            b + ": key 'T_BS': expected a 4x4 matrix, got rows: 4, cols: 3");
  const std::string c = tmp.Write("c.yaml", Replace(good, "0, 0, 0, 1]", "0, 0, 1]"));
  EXPECT_EQ(ErrorOf([&] { LoadEurocCameraSensor(c); }),
            c + ": key 'T_BS.data': expected a sequence of 16 numbers, got a sequence of 15");
}

}  // namespace
}  // namespace tdvio

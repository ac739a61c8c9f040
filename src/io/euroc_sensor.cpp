// EuRoC ASL sensor.yaml files (see tdvio/io/euroc_sensor.h).
#include "tdvio/io/euroc_sensor.h"

#include "tdvio/core/error.h"
#include "io/yaml_util.h"

namespace tdvio {
namespace {

/// EuRoC prints T_BS with ~12 significant digits.
constexpr double kRotationTolerance = 1e-5;

}  // namespace

Eigen::Isometry3d LoadEurocSensorExtrinsics(const std::string& sensor_yaml) {
  return YamlView::LoadFile(sensor_yaml).GetRigidTransform("T_BS", kRotationTolerance);
}

CameraImuCalibration LoadEurocCameraSensor(const std::string& camera_sensor_yaml,
                                           const std::string& imu_sensor_yaml) {
  const YamlView cam = YamlView::LoadFile(camera_sensor_yaml);
  const std::string type = cam.GetString("sensor_type", "camera");
  if (type != "camera") cam.Fail("sensor_type", "'camera'", "'" + type + "'");
  const std::string model = cam.GetString("camera_model");
  if (model != "pinhole") cam.Fail("camera_model", "'pinhole'", "'" + model + "'");

  CameraImuCalibration calib;
  CameraIntrinsics& in = calib.intrinsics;
  const std::string dist = cam.GetString("distortion_model");
  if (!ParseDistortionModel(dist, &in.distortion)) {
    cam.Fail("distortion_model", "one of radial-tangential, equidistant, none",
             "'" + dist + "'");
  }
  const std::vector<double> k = cam.GetDoubles("intrinsics", 4);
  in.fu_px = k[0];
  in.fv_px = k[1];
  in.cu_px = k[2];
  in.cv_px = k[3];
  if (in.distortion != DistortionModel::kNone || cam.Has("distortion_coefficients")) {
    const std::vector<double> d = cam.GetDoubles("distortion_coefficients", 4);
    in.distortion_coeffs = Eigen::Vector4d(d[0], d[1], d[2], d[3]);
  }
  const std::vector<int64_t> res = cam.GetInts("resolution", 2);
  in.width_px = static_cast<int>(res[0]);
  in.height_px = static_cast<int>(res[1]);
  const std::string why = in.validate();
  if (!why.empty()) throw InputError(camera_sensor_yaml + ": " + why);

  const Eigen::Isometry3d T_body_cam = cam.GetRigidTransform("T_BS", kRotationTolerance);
  Eigen::Isometry3d T_body_imu = Eigen::Isometry3d::Identity();
  if (!imu_sensor_yaml.empty()) T_body_imu = LoadEurocSensorExtrinsics(imu_sensor_yaml);
  calib.set_T_C_I(T_body_cam.inverse() * T_body_imu);
  calib.td_s = 0.0;
  return calib;
}

ImuNoise LoadEurocImuSensor(const std::string& imu_sensor_yaml) {
  const YamlView imu = YamlView::LoadFile(imu_sensor_yaml);
  const std::string type = imu.GetString("sensor_type", "imu");
  if (type != "imu") imu.Fail("sensor_type", "'imu'", "'" + type + "'");
  ImuNoise n;
  n.gyro_noise_density = imu.GetDouble("gyroscope_noise_density");
  n.gyro_random_walk = imu.GetDouble("gyroscope_random_walk");
  n.accel_noise_density = imu.GetDouble("accelerometer_noise_density");
  n.accel_random_walk = imu.GetDouble("accelerometer_random_walk");
  n.rate_hz = imu.GetDouble("rate_hz");
  const std::string why = n.validate();
  if (!why.empty()) throw InputError(imu_sensor_yaml + ": " + why);
  return n;
}

}  // namespace tdvio

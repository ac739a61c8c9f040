// EuRoC ASL sensor.yaml files (mav0/cam0/sensor.yaml, mav0/imu0/sensor.yaml), which users
// have next to their data: T_BS (sensor S in the body frame, {rows, cols, data}), and for
// a camera: camera_model (pinhole), intrinsics [fu fv cu cv], distortion_model
// ("radial-tangential" | "equidistant" | "none"), distortion_coefficients, resolution;
// for an IMU: the four noise densities and rate_hz. The "%YAML:1.0" first line is accepted.
// Bad files throw tdvio::InputError naming the file and the key.
#pragma once

#include <string>

#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"

namespace tdvio {

/// Camera calibration from a camera sensor.yaml. T_C_I = T_BS_cam^-1 * T_BS_imu: with
/// imu_sensor_yaml empty the body frame is taken as the IMU frame (true for EuRoC, whose
/// imu0 T_BS is identity), so T_C_I = T_BS_cam^-1. td_s = 0 (EuRoC is hardware-synced).
CameraImuCalibration LoadEurocCameraSensor(const std::string& camera_sensor_yaml,
                                           const std::string& imu_sensor_yaml = "");

/// IMU noise from an IMU sensor.yaml (gyroscope_/accelerometer_ noise_density and
/// random_walk, rate_hz). Validated.
ImuNoise LoadEurocImuSensor(const std::string& imu_sensor_yaml);

/// T_BS of any EuRoC sensor.yaml (body <- sensor), checked to be a rigid transform.
Eigen::Isometry3d LoadEurocSensorExtrinsics(const std::string& sensor_yaml);

}  // namespace tdvio

// Sensor calibration types: camera intrinsics, camera-IMU extrinsics and time offset,
// IMU noise (Kalibr's four densities).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {

enum class DistortionModel { kNone, kRadtan, kEquidistant };

/// "none" | "radtan" | "equidistant" (Kalibr names; "radial-tangential" and "equi" accepted
/// by the loader). Returns false for an unknown name.
bool ParseDistortionModel(const std::string& name, DistortionModel* model);
std::string DistortionModelName(DistortionModel model);

/// Pinhole intrinsics plus distortion, in Kalibr's conventions (pixel centres at integers).
struct CameraIntrinsics {
  double fu_px = 0, fv_px = 0, cu_px = 0, cv_px = 0;
  DistortionModel distortion = DistortionModel::kNone;
  /// radtan: k1 k2 p1 p2; equidistant: k1 k2 k3 k4; none: zeros.
  Eigen::Vector4d distortion_coeffs = Eigen::Vector4d::Zero();
  int width_px = 0, height_px = 0;

  /// "" when valid, else the reason.
  std::string validate() const;
};

/// Camera-IMU calibration: T_C_I (Kalibr's T_cam_imu) and the time offset td
/// (t_imu = t_cam + td_s; Kalibr's timeshift_cam_imu).
struct CameraImuCalibration {
  CameraIntrinsics intrinsics;
  Eigen::Quaterniond q_C_I = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_C_I = Eigen::Vector3d::Zero();  ///< origin of I expressed in C.
  double td_s = 0.0;

  Eigen::Isometry3d T_C_I() const;
  void set_T_C_I(const Eigen::Isometry3d& T_C_I);
};

/// Continuous-time IMU noise densities as in Kalibr's imu.yaml.
struct ImuNoise {
  double gyro_noise_density = 0;    ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 0;      ///< [rad/s^2/sqrt(Hz)]
  double accel_noise_density = 0;   ///< [m/s^2/sqrt(Hz)]
  double accel_random_walk = 0;     ///< [m/s^3/sqrt(Hz)]
  double rate_hz = 0;               ///< nominal sample rate (Kalibr update_rate)

  /// "" when valid, else the reason.
  std::string validate() const;
};

}  // namespace tdvio

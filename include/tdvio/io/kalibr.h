// Kalibr calibration files (docs/DESIGN.md, "Formats"):
//  - camchain(-imucam).yaml: camN: camera_model, intrinsics, distortion_model,
//    distortion_coeffs, resolution, T_cam_imu (4x4, maps IMU points into the camera:
//    our T_C_I), timeshift_cam_imu (t_imu = t_cam + timeshift: our td_s);
//  - imu.yaml: the four noise densities and update_rate (top level, or under imu0:);
//  - aprilgrid target yaml: tagRows, tagCols, tagSize, tagSpacing.
// Bad files throw tdvio::InputError naming the file and the key (see yaml_util.h).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"
#include "tdvio/frontend/aprilgrid_target.h"

namespace tdvio {

/// 1-sigma uncertainties of a camera-IMU calibration, written next to it.
struct CameraImuSigmas {
  double td_sigma_s = 0;
  /// Rotation error of T_C_I as a rotation vector [rad], in the components the
  /// estimator uses for its error state (documented by the writer of the values).
  Eigen::Vector3d rot_sigma_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d trans_sigma_m = Eigen::Vector3d::Zero();  ///< of p_C_I [m]
};

/// Everything read for one camera of a camchain file.
struct KalibrCamchainEntry {
  CameraImuCalibration calib;         ///< T_C_I identity when has_T_cam_imu is false
  bool has_T_cam_imu = false;
  bool has_timeshift = false;         ///< td_s = 0 when false
  std::optional<CameraImuSigmas> sigmas;  ///< when T_cam_imu_sigma / timeshift_cam_imu_sigma exist
};

/// Reads camera `camera` of a Kalibr camchain. camera_model must be "pinhole";
/// distortion_model radtan | equidistant | none ("radial-tangential", "equi" accepted);
/// intrinsics 4 values; distortion_coeffs 4 values (may be absent or empty for none);
/// resolution 2; T_cam_imu optional (4x4, rotation orthonormal within 1e-6, last row
/// 0 0 0 1); timeshift_cam_imu optional (0).
KalibrCamchainEntry ReadKalibrCamchainEntry(const std::string& path,
                                            const std::string& camera = "cam0");

/// Same, just the calibration. *has_T_cam_imu (if given) tells whether T_cam_imu was in
/// the file; when it was not, T_C_I is identity and the caller decides what to do.
CameraImuCalibration LoadKalibrCamchain(const std::string& path,
                                        const std::string& camera = "cam0",
                                        bool* has_T_cam_imu = nullptr);

/// Camera cam0 of a camchain as the filter's initial guess: InputError when the file has no
/// T_cam_imu (the estimator needs one).
CameraImuCalibration LoadInitialCamchain(const std::string& path);

/// Writes a Kalibr camchain with one camera (`camera`), plus T_cam_imu_sigma
/// ({rot_rad: [3], trans_m: [3]}) and timeshift_cam_imu_sigma when sigmas are given.
/// Numbers are printed exactly (shortest round-trip form). Throws InputError when the
/// calibration is invalid or the file cannot be written.
void WriteKalibrCamchain(const std::string& path, const CameraImuCalibration& calib,
                         const std::optional<CameraImuSigmas>& sigmas = std::nullopt,
                         const std::string& camera = "cam0");

/// Reads a Kalibr imu.yaml (keys at the top level or under imu0:): accelerometer_/
/// gyroscope_ noise_density and random_walk, update_rate. Validated (all > 0).
ImuNoise LoadKalibrImu(const std::string& path);

/// Reads a Kalibr aprilgrid target yaml (target_type 'aprilgrid', tagRows, tagCols,
/// tagSize [m], tagSpacing [ratio]; optional tagFamily, default tag36h11). Validated.
AprilGridTarget LoadAprilGrid(const std::string& path);

/// Writes `target` as a Kalibr aprilgrid target yaml (read back by LoadAprilGrid). Throws
/// InputError when target.validate() fails or the file cannot be written.
void WriteKalibrAprilGrid(const std::string& path, const AprilGridTarget& target);

}  // namespace tdvio

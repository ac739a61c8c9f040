// The true (or reference) camera-IMU calibration an estimate is compared with, from any of
// the files users have: a Kalibr camchain (cam0: T_cam_imu, timeshift_cam_imu), tdvio_sim's
// truth.yaml, or a minimal truth file with top-level `timeshift_cam_imu` and `T_cam_imu`
// (as in the shared OpenVINS-simulated run). Throws InputError naming the file and key.
#pragma once

#include <string>

#include "tdvio/core/calibration.h"

namespace tdvio {

/// Reads T_cam_imu and timeshift_cam_imu (and, from a camchain, the intrinsics).
CameraImuCalibration LoadTrueCalibration(const std::string& path);

}  // namespace tdvio

// Error of an estimated camera-IMU calibration against the truth (or a reference).
#pragma once

#include "tdvio/core/calibration.h"

namespace tdvio {
namespace eval {

struct CalibrationError {
  double td_error_s = 0;          ///< estimate - truth
  double rotation_error_rad = 0;  ///< angle of R_C_I_est * R_C_I_true^T
  Eigen::Vector3d rotation_error_vec_rad = Eigen::Vector3d::Zero();  ///< Log of the same
  Eigen::Vector3d translation_error_m = Eigen::Vector3d::Zero();     ///< p_C_I est - truth
};

CalibrationError CompareCalibration(const CameraImuCalibration& estimate,
                                    const CameraImuCalibration& truth);

}  // namespace eval
}  // namespace tdvio

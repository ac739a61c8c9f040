// TD-ICP's other target sensors (Kelly & Sukhatme 2010, sec. 4.2.3 and 7): the camera
// calibrated against wheel odometry (yaw) or a pan-tilt unit instead of the IMU, read from
// CSV files `t_ns,yaw_rad` or `t_ns,pan_rad,tilt_rad` (docs/DESIGN.md, "Formats"). The target
// curves: R = Rz(yaw), resp. Rz(pan) Ry(tilt) (calib/orientation_curve_encoders.h).
// Derivation: docs/math/tdicp.md ("Encoder target curves").
#pragma once

#include <string>

#include "tdvio/calib/tdicp_calibration.h"
#include "tdvio/core/calibration.h"
#include "tdvio/core/dataset.h"
#include "tdvio/core/options_table.h"

namespace tdvio {

/// The target sensor: the IMU (gyro integration), wheel odometry (yaw) or a pan-tilt unit.
enum class TdIcpSensor { kImu, kWheelYaw, kPanTilt };
inline constexpr OptionChoice<TdIcpSensor> kTdIcpSensorChoices[] = {
    {TdIcpSensor::kImu, "imu"}, {TdIcpSensor::kWheelYaw, "wheel"}, {TdIcpSensor::kPanTilt, "pantilt"}};

/// The encoder's file in a dataset folder: mav0/wheel0/data.csv, mav0/pantilt0/data.csv
/// (what tdvio_sim writes); "" for the IMU.
std::string DefaultEncoderCsv(TdIcpSensor sensor);

/// Reads the encoder file (InputError naming the file and line of a malformed line, a
/// non-finite angle, a stamp not after the previous one, a missing column) and registers the
/// camera's board curve against it (CalibrateTdIcpAgainst): calib.q_C_I is then R_C_E, the
/// rotation from the encoder's frame (wheel: the platform; pan-tilt: the head at zero
/// angles) to the camera, and td_s the camera's offset to the encoder's clock. sigma_rad:
/// the encoder's angle noise (target covariance). With a wheel only the direction of the yaw
/// axis in the camera is observable, not the rotation about it.
TdIcpCalibration CalibrateTdIcpEncoder(const Dataset& dataset, TdIcpSensor sensor,
                                       const std::string& csv_path, double sigma_rad,
                                       const CameraImuCalibration& initial,
                                       const TdIcpCalibrationOptions& options);

}  // namespace tdvio

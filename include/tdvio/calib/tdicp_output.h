// What tdvio_tdicp writes: the Kalibr camchain of the TD-ICP calibration (through the
// project's Kalibr writer, tdvio/io/kalibr.h) and tdicp.json beside it.
#pragma once

#include <ostream>
#include <string>

#include "tdvio/calib/tdicp_calibration.h"

namespace tdvio {

/// What was run, for tdicp.json.
struct TdIcpRunInfo {
  std::string dataset, camchain, imu, source = "board";
  std::string target_sensor = "imu", target_csv;  ///< imu | wheel | pantilt, and its file
  double injected_shift_s = 0;       ///< added to every camera stamp before the run
  double rotation_offset_deg = 0;    ///< applied to the input rotation before the run
};

/// Kalibr camchain: timeshift_cam_imu = TD-ICP's td, T_cam_imu with TD-ICP's rotation and
/// the input's translation, timeshift_cam_imu_sigma and T_cam_imu_sigma (rot_rad: sqrt of
/// the diagonal of the rotation covariance of R_C_I's right perturbation; trans_m: 0, not
/// estimated), followed by comments saying so. Throws InputError when !calibration.ok or
/// the file cannot be written. With an encoder target (target_sensor wheel | pantilt) the
/// file says that "imu" in its keys stands for the encoder's frame and clock.
void WriteTdIcpCamchain(const std::string& path, const TdIcpCalibration& calibration,
                        const std::string& target_sensor = "imu");

/// tdicp.json: inputs, options, result (td, tau, sigmas, rotation and its change, window,
/// bias, iterations, inliers, residual RMS, wall time) and the per-iteration history.
void WriteTdIcpJson(std::ostream& os, const TdIcpRunInfo& info,
                    const TdIcpCalibrationOptions& options, const TdIcpCalibration& calibration);

/// One line per option, "key: value" (the effective configuration, printed at start).
void PrintTdIcpOptions(std::ostream& os, const TdIcpCalibrationOptions& options);

}  // namespace tdvio

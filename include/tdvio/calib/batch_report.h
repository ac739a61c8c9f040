// The batch calibration's outputs: the Kalibr-style report (residual statistics per sensor,
// td and T_cam_imu with sigmas), the Kalibr camchain yaml with the sigmas, a JSON summary;
// and the seed from the map filter's estimates.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/filter/estimator.h"

namespace tdvio {

/// The report printed at the end of a batch calibration.
void PrintBatchReport(std::ostream& os, const BatchCalibrationResult& result);

/// The calibration as a Kalibr camchain (cam0) with T_cam_imu_sigma and
/// timeshift_cam_imu_sigma (rotation sigmas in the tangent of BatchCalibrationResult).
void WriteBatchCalibrationYaml(const std::string& path, const BatchCalibrationResult& result);

/// td, T_cam_imu (row-major 4x4), the sigmas, the covariance, residual statistics, counts
/// and times as JSON. Throws InputError when the file cannot be written.
void WriteBatchSummaryJson(const std::string& path, const BatchCalibrationResult& result);

/// The seed of a map-mode filter run over the recording (board landmarks): its final td,
/// T_C_I and board tilt, and its IMU states (records with imu_estimated) moved into the
/// board frame with that tilt (board origin = G origin). Intrinsics from `intrinsics_of`.
/// Throws InputError when no state was estimated.
BatchSeed BatchSeedFromFilter(const CameraImuCalibration& intrinsics_of,
                              const std::vector<EstimateSnapshot>& states);

}  // namespace tdvio

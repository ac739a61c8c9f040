// What tdvio_lcm_node prints and writes at shutdown: the node's and the estimator's counters,
// the final td and T_cam_imu with their sigmas, and the final calibration file.
#pragma once

#include <ostream>
#include <string>

#include "tdvio/core/calibration.h"
#include "tdvio/pipeline/streaming_estimator.h"
#include "lcm/lcm_node.h"

namespace tdvio {

/// Messages received, skipped by cause, published; the streaming status; the final estimate.
void PrintNodeReport(std::ostream& os, const LcmNode& node, const StreamingEstimator& estimator);

/// The final calibration (intrinsics of `initial`, T_cam_imu and td of `latest`) as a Kalibr
/// camchain with the sigmas (WriteKalibrCamchain). InputError when it cannot be written.
void WriteNodeCalibration(const std::string& path, const CameraImuCalibration& initial,
                          const StreamOutput& latest);

}  // namespace tdvio

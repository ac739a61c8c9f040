#include "tdvio/calib/tdicp_encoder.h"

#include <cmath>

#include "tdvio/core/error.h"
#include "calib/orientation_curve_encoders.h"
#include "io/encoder_csv.h"

namespace tdvio {

std::string DefaultEncoderCsv(TdIcpSensor sensor) {
  switch (sensor) {
    case TdIcpSensor::kImu: return "";
    case TdIcpSensor::kWheelYaw: return kWheelCsvPath;
    case TdIcpSensor::kPanTilt: return kPanTiltCsvPath;
  }
  return "";
}

TdIcpCalibration CalibrateTdIcpEncoder(const Dataset& dataset, TdIcpSensor sensor,
                                       const std::string& csv_path, double sigma_rad,
                                       const CameraImuCalibration& initial,
                                       const TdIcpCalibrationOptions& options) {
  if (sensor == TdIcpSensor::kImu) {
    throw InputError("TD-ICP encoder target: the sensor is the IMU (use CalibrateTdIcp)");
  }
  if (!(sigma_rad > 0) || !std::isfinite(sigma_rad)) {
    throw InputError("TD-ICP encoder target: the angle sigma must be finite and > 0");
  }
  const std::vector<EncoderSample> samples =
      ReadEncoderCsv(csv_path, sensor == TdIcpSensor::kWheelYaw ? 1 : 2);
  if (samples.size() < 3) {
    throw InputError(csv_path + ": " + std::to_string(samples.size()) +
                     " encoder samples (need at least 3)");
  }
  return CalibrateTdIcpAgainst(dataset, EncoderCurve(sensor, samples, sigma_rad), initial, options);
}

}  // namespace tdvio

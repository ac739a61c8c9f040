// Angle encoders for TD-ICP's other target sensors (Kelly & Sukhatme 2010, sec. 4.2.3):
//   wheel odometry yaw:  t_ns,yaw_rad
//   pan-tilt unit:       t_ns,pan_rad,tilt_rad
// Lines starting with '#' and blank lines are passed over. A malformed line, a non-finite
// angle or a stamp not after the previous one is an InputError naming file and line.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace tdvio {

/// Where a dataset folder has them (what tdvio_sim writes).
inline constexpr const char* kWheelCsvPath = "mav0/wheel0/data.csv";
inline constexpr const char* kPanTiltCsvPath = "mav0/pantilt0/data.csv";

struct EncoderSample {
  int64_t t_ns = 0;
  Eigen::Vector2d angles_rad = Eigen::Vector2d::Zero();  ///< (yaw, 0) or (pan, tilt)
};

/// angles: 1 (yaw) or 2 (pan, tilt) columns after t_ns.
std::vector<EncoderSample> ReadEncoderCsv(const std::string& path, int angles);

/// Writes the same format with a header line naming the columns.
void WriteEncoderCsv(const std::string& path, const std::vector<EncoderSample>& samples,
                     int angles);

}  // namespace tdvio

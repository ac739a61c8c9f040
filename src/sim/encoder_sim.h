// Simulated angle encoders for TD-ICP's other sensors (Kelly & Sukhatme 2010, sec. 7: the
// PR2's base odometry and head pan-tilt unit): the Euler angles of the simulated body frame Y
// (R_G_Y = Rz(yaw) Ry(pitch) Rx(roll), sim/trajectory.h) at every ground-truth sample, with
// white noise, stamped in the encoder's clock (EncoderSimConfig::td_s). Wheel odometry reads
// yaw (the trajectory must not pitch or roll); a pan-tilt unit reads (pan, tilt) = (yaw,
// pitch) (no roll). SimulationConfig::validate checks both.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/dataset.h"
#include "io/encoder_csv.h"
#include "sim/sim_config.h"

namespace tdvio {
namespace sim {

/// Samples of encoder.kind (none: empty) at the ground-truth stamps t (IMU clock), stamped
/// t - encoder.td_s, from R_G_Y = R_G_I R_Y_I^T (R_Y_I the config's mounting); noise
/// encoder.sigma_rad per angle from stream kImuNoise of `seed` + 1.
std::vector<EncoderSample> SimulateEncoder(const std::vector<GroundTruthSample>& groundtruth,
                                           const Eigen::Matrix3d& R_Y_I,
                                           const EncoderSimConfig& encoder, uint64_t seed);

/// The encoder's file in the dataset layout: "mav0/wheel0/data.csv" or
/// "mav0/pantilt0/data.csv" ("" for none).
std::string EncoderCsvPath(EncoderSimConfig::Kind kind);

}  // namespace sim
}  // namespace tdvio

// Simulated angle encoders for TD-ICP's other sensors (Kelly & Sukhatme 2010, sec. 7: the
// PR2's base odometry and head pan-tilt unit): the Euler angles of the simulated body frame Y
// (R_G_Y = Rz(yaw) Ry(pitch) Rx(roll), sim/trajectory.h) at every ground-truth sample, stamped
// in the reference (IMU) clock, with white noise. Wheel odometry reads yaw (the trajectory
// must not pitch or roll); a pan-tilt unit reads (pan, tilt) = (yaw, pitch) (no roll).
#pragma once

#include <cstdint>
#include <vector>

#include "io/encoder_csv.h"
#include "sim/simulator.h"

namespace tdvio {
namespace sim {

enum class EncoderKind { kWheelYaw, kPanTilt };

/// Samples of `kind` from run.dataset.groundtruth (R_G_Y = R_G_I R_Y_I^T with R_Y_I the
/// config's mounting), noise sigma_rad per angle from stream kImuNoise of `seed` + 1.
std::vector<EncoderSample> SimulateEncoder(const SimulatedRun& run, const Eigen::Matrix3d& R_Y_I,
                                           EncoderKind kind, double sigma_rad, uint64_t seed);

}  // namespace sim
}  // namespace tdvio

// IMU measurement generation from a true trajectory (docs/math/simulator.md, "IMU"):
//   w_m = w_I + bg + n_g,   a_m = R_I_G (a_G - g_G) + ba + n_a,   g_G = (0, 0, -g),
// the true signal taken at internal_rate and averaged (or decimated) to the output rate;
// white noise sigma = density / sqrt(dt), bias random walk step sigma = rw * sqrt(dt).
#pragma once

#include <cstdint>
#include <vector>

#include "tdvio/core/types.h"
#include "sim/sim_config.h"
#include "sim/trajectory.h"

namespace tdvio {
namespace sim {

struct ImuSimOutput {
  std::vector<ImuSample> imu;
  std::vector<GroundTruthSample> groundtruth;  ///< at the IMU stamps, with v and biases
  Eigen::Vector3d bg0_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba0_mps2 = Eigen::Vector3d::Zero();
};

/// Noiseless measurement of the trajectory at t_s: (w_I, specific force in I).
void TrueImuSignal(const TrajectoryState& state, double gravity_mps2, Eigen::Vector3d* w_I,
                   Eigen::Vector3d* f_I);

/// IMU samples k = 0 .. floor(duration * rate), stamped t0_ns + k * dt_ns. Assumes a valid
/// config.
ImuSimOutput SimulateImu(const Trajectory& trajectory, const SimulationConfig& config,
                         uint64_t seed);

}  // namespace sim
}  // namespace tdvio

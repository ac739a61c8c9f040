// The process noise between the frames of the map mode's first window and the state's time
// (docs/math/map_update.md, "Process noise in the first window").
//
// The first window's frames are updated together against the IMU state at the last frame's
// time t_s: the pose at an earlier frame's time t_k is predicted by moving that state back
// along the IMU data (Propagator::ShiftValue). The true pose there differs from that
// prediction not only by Phi(t_k <- t_s) times the state's error but also by the IMU noise
// between t_k and t_s: e_k = dx_k - Phi(t_k <- t_s) dx_s. Left out, a second of gyro noise
// (0.9 mrad for the Xsens-class IMU of the ks-board scenarios) is taken for information the
// board's corners give to 0.1 mrad per frame, and the gyro bias comes out overconfident
// (ks-board1, calibration known, exact start: IMU NEES 45 of 15, bias NEES 30 of 3).
//
// Backwards from t_s, with Phi_k and Q_k the IMU's transition and noise from the earlier
// time to the later of one interval (Propagator::PredictValue):
//   e_{k} = Phi_k^-1 e_{k+1} - Phi_k^-1 n_k,  n_k ~ N(0, Q_k),  e = 0 at t_s,
// so C_kk = Phi_k^-1 (C_{k+1,k+1} + Q_k) Phi_k^-T and C_kj = Phi_k^-1 C_{k+1,j} (j later).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "state/imu_state.h"

namespace tdvio {

/// The joint covariance (6F x 6F, the frames' order) of the F frames' IMU pose errors
/// [dtheta_G, dp_G_I] at t_s + dt_ns[k] given the IMU state x_s at t_s, from the IMU noise
/// between them (see above). dt_ns[k] <= 0, in any order; a frame at dt 0 has a zero block.
/// False (with *why) when the IMU data do not cover the window or a dt is positive.
bool WindowPoseNoise(const ImuStateValue& x_s, int64_t t_s_ns, const std::vector<int64_t>& dt_ns,
                     const ImuBuffer& imu, const Propagator& propagator, Eigen::MatrixXd* cov,
                     std::string* why);

}  // namespace tdvio

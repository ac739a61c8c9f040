// Initial state guesses of the Estimator (Li & Mourikis 2014 sec. 4.1 leaves initialisation
// open): what each initialiser returns before the Estimator builds the state and its
// covariance, and the IMU-only static initialiser used by the MSCKF (no map).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "tdvio/filter/estimator_options.h"
#include "tdvio/propagation/imu_buffer.h"
#include "tdvio/state/imu_state.h"

namespace tdvio {

/// An initial IMU state at IMU time t_ns, as found by one initialiser.
struct InitGuess {
  ImuStateValue x;
  int64_t t_ns = 0;
  /// From a PnP camera pose (map mode): the IMU error then depends on the extrinsic, td and
  /// board-gravity errors (the Estimator adds these correlations to the prior).
  bool from_camera_pose = false;
  bool board = false;                                       ///< board-gravity variable needed
  Eigen::Matrix3d R_G_B = Eigen::Matrix3d::Identity();
};

/// IMU-only static initialisation over [t_ns - io.static_window_s, t_ns] (the platform at
/// rest): roll/pitch from the mean specific force (it points up in G at rest), yaw 0,
/// position 0, v = 0, gyro bias = mean rate, accelerometer bias = the mean specific force
/// minus gravity rotated into I (its magnitude error; the direction is taken as exact).
/// False with the reason in *why when the window is not covered, has fewer than
/// io.min_static_samples samples, or the specific-force norm varies more than
/// io.max_static_accel_std_mps2 (moving).
bool ImuStaticInit(const ImuBuffer& imu, int64_t t_ns, const InitOptions& io, double gravity_mps2,
                   InitGuess* guess, std::string* why);

}  // namespace tdvio

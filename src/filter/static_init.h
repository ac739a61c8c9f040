// Initial state guesses of the Estimator (Li & Mourikis 2014 sec. 4.1 leaves initialisation
// open): what each initialiser returns before the Estimator builds the state and its
// covariance, and the IMU-only static initialiser used by the MSCKF (no map).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "tdvio/filter/estimator_options.h"
#include "filter/imu_static_init.h"
#include "propagation/imu_buffer.h"
#include "state/imu_state.h"

namespace tdvio {

/// An initial IMU state at IMU time t_ns, as found by one initialiser.
struct InitGuess {
  ImuStateValue x;
  int64_t t_ns = 0;
  /// From a PnP camera pose (map mode): the IMU error then depends on the extrinsic, td and
  /// board-gravity errors (the Estimator adds these correlations to the prior).
  bool from_camera_pose = false;
  bool board = false;                                       ///< board-gravity variable needed
  /// R_G_B from the accelerometer rotated by the PnP orientations (its error then follows
  /// the extrinsic rotation's); false when it was known (a re-initialisation).
  bool board_from_accelerometer = true;
  /// From ground truth (init.mode groundtruth): the prior is InitOptions' groundtruth_*
  /// sigmas for what the truth has (velocity, biases: else the initialiser's sigmas).
  bool from_ground_truth = false;
  bool has_velocity = true;
  bool has_biases = true;
  Eigen::Matrix3d R_G_B = Eigen::Matrix3d::Identity();
};

/// IMU-only static initialisation (docs/math/static_init.md): roll/pitch from the mean
/// specific force of a rest window (it points up in G at rest), yaw 0, position 0, v = 0,
/// gyro bias = mean rate, accelerometer bias = the mean specific force minus gravity rotated
/// into I (its magnitude error; the direction is taken as exact).
/// - io.wait_for_motion false: the rest window is [t_ns - io.static_window_s, t_ns] and the
///   guess is at t_ns.
/// - io.wait_for_motion true: the guess is only given once the last io.motion_window_s
///   before t_ns departs from the rest (filter/imu_static_init.h); the rest window then ends
///   io.motion_margin_s before that short window, and the guess is at its end (the caller
///   propagates it to t_ns).
/// False with the reason in *why when the windows are not covered, the rest window has
/// fewer than io.min_static_samples samples, its specific-force norm varies more than
/// io.max_static_accel_std_mps2 or (waiting for motion) a sub-window mean departs from it
/// (moving), or when still waiting for motion.
bool ImuStaticInit(const ImuBuffer& imu, int64_t t_ns, const InitOptions& io, double gravity_mps2,
                   InitGuess* guess, std::string* why);

}  // namespace tdvio

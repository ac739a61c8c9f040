// Iterated EKF update of the map mode (docs/math/map_update.md, "Iterated update"): while
// the state's uncertainty spreads the predicted pixels by more than the pixel noise (the
// first updates, from priors of tens of milliseconds in td and degrees in attitude), one
// linearisation is far from the truth and leaves an overconfident posterior that the
// chi-square gate then turns into a lock-out. Gauss-Newton on the prior and the frames'
// observations instead: at each iterate x_i = x0 [+] dx_i the observations of a frame taken
// dt before the state's frame are predicted from the IMU pose at the iterate's time
// t_cam + dt + td_i, reached from the state's time t_cam + td_0 along the IMU data
// (Propagator::ShiftValue; not the first-order eq. 26 of Li & Mourikis), with the iterate's
// extrinsics and board tilt, and re-linearised there;
//   dx_{i+1} = P H_i^T (H_i P H_i^T + R)^-1 (r_i + H_i dx_i),
// over the observations the chi-square gate admitted at the prior, each step halved while
// it does not lower the objective dx^T P^-1 dx + r(dx)^T R^-1 r(dx). The state and P are then
// set by one EKF update from the prior with the last linearisation. The state stays at its
// time t_cam + td_0. Several frames make one update at the end of the first window
// (update.first_window_s): one frame alone does not tell td from the initial pose.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/types.h"
#include "propagation/imu_buffer.h"
#include "propagation/propagator.h"
#include "state/state.h"
#include "update/map_updater.h"

namespace tdvio {

struct MapIterationOptions {
  int max_iterations = 10;         ///< linearisations at most (1: the plain EKF update)
  double tolerance_sigma = 1e-3;   ///< converged when a step is below this (prior sigmas)
  /// A step that does not lower the objective (prior + observations) is halved, up to this
  /// many times; then the iteration stops at the last accepted iterate.
  int max_step_halvings = 4;
};

/// One frame of an update, with its camera stamp minus that of the frame the state was
/// propagated to (0 for that frame, < 0 for the earlier frames of a window).
struct MapUpdateFrame {
  CameraFrame frame;
  int64_t dt_ns = 0;
  /// The IMU noise between its time and the state's in its pose error (the diagonal block of
  /// WindowPoseNoise, update/window_pose_noise.h): in the gate's S_i.
  Eigen::Matrix<double, 6, 6> pose_noise_cov = Eigen::Matrix<double, 6, 6>::Zero();
};

struct MapIterationResult {
  /// The update for StateHelper::EkfUpdate: the last linearisation whitened (R = I) and
  /// QR-compressed, r replaced by r + H dx (the innovation against the prior).
  MapLinearization lin;
  Eigen::VectorXd dx;    ///< the correction from the prior (over lin.vars)
  int iterations = 0;    ///< linearisations done (of the whole batch)
  bool converged = false;
  std::string why;       ///< why the iteration stopped early ("" when converged)
};

/// The linearisation point of the iterate x0 [+] dx (dx over `vars`, the order of
/// MapUpdater::Linearize) for a frame dt_ns from the state's frame: the IMU state moved from
/// the state's time by dt_ns + dx's td component along the IMU data (clamped to the
/// buffer), with the iterate's extrinsics and board tilt, and d(pose there)/d(IMU error at
/// the state's time). w_I_rad_s: the rate at the state's time (used when nothing moves).
/// False (with why) if the move fails.
bool IteratePoint(const State& state, const std::vector<Variable*>& vars,
                  const MapUpdater& updater, const Eigen::VectorXd& dx, int64_t dt_ns,
                  const Eigen::Vector3d& w_I_rad_s, const ImuBuffer& imu,
                  const Propagator& propagator, MapLinearizationPoint* at, std::string* why);

/// Frames' linearisations stacked in order (AppendRows), each frame's G in its own 6-column
/// block (frame i: columns 6i..6i+5; zero where a frame has none); G empty when no frame has
/// one. identity_noise: whitened rows, R left empty.
MapLinearization StackFrames(std::vector<MapLinearization>&& frames, bool identity_noise);

/// The frames linearised at the iterate dx and stacked (rows in frame order, counts summed),
/// with or without the gate; whiten: each frame's rows multiplied by R^-1/2 and R left
/// empty (the identity: a window's thousands of rows), else R block diagonal. A frame whose point cannot be reached is left out (and
/// named in *why). `dx` may be empty (the prior).
MapLinearization LinearizeFrames(State* state, const std::vector<MapUpdateFrame>& frames,
                                 const MapUpdater& updater, const Eigen::VectorXd& dx,
                                 bool gate, bool whiten, const Eigen::Vector3d& w_I_rad_s,
                                 const ImuBuffer& imu, const Propagator& propagator,
                                 std::string* why);

/// Iterates from lin0, the frames' linearisation at the prior (whitened first if it has an R) (state->t_ns() = the
/// (state->t_ns() = the state's frame's t_cam + td_0), over the observations lin0 kept (frames holds them), in
/// information form (m x m systems, m the error dimension, whatever the number of rows).
/// Does not change the state.
/// pose_noise (6F x 6F, the frames' order; WindowPoseNoise): the IMU noise between the
/// frames' times and the state's, marginalised in every linearisation (FoldPoseNoise); empty:
/// none (lin0 and the iterates then need no G).
MapIterationResult IterateMapUpdate(State* state, const std::vector<MapUpdateFrame>& frames,
                                    const MapUpdater& updater, const MapLinearization& lin0,
                                    const Eigen::Vector3d& w_I_rad_s, const ImuBuffer& imu,
                                    const Propagator& propagator,
                                    const MapIterationOptions& options,
                                    const Eigen::MatrixXd& pose_noise = Eigen::MatrixXd());

/// Whitened rows r = H dx + G w + n (n ~ N(0, I), w ~ N(0, pose_noise)) made rows over dx alone
/// with the marginal noise G pose_noise G^T + I whitened: [H G | r] QR-compressed to at most
/// dx's + w's dimension rows, then multiplied by L^-1, L L^T = I + G_c pose_noise G_c^T; G
/// left empty. *dropped_sq = |r|^2 - |r_c|^2, the part of the objective r^T (I + G S G^T)^-1 r
/// that the compression leaves out (the rows orthogonal to [H G]; 0 when nothing was
/// compressed). No-op when lin->G is empty. False (lin unusable) when I + G_c S G_c^T is
/// numerically not positive definite (the huge Jacobians of a far-off iterate); throws
/// FilterError when pose_noise does not match G's columns.
bool FoldPoseNoise(MapLinearization* lin, const Eigen::MatrixXd& pose_noise, double* dropped_sq);

}  // namespace tdvio

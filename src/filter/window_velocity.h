// The initial velocity error of the MSCKF's first window from its bearings
// (docs/math/msckf.md, "The velocity error of the first window").
//
// The first window's clones are propagated from the initial guess, whose velocity error
// (0.5 m/s sigma) moves clone i by dv (t_i - t_0): ~1 m over qs-vio's 1 s window, more than
// the window's baseline, so most points triangulate behind a camera and the first update has
// nothing to use, at any td (docs/RESULTS.md §3, seed 2, +60 ms, trial 73). With the clone
// attitudes from the gyro (good to a degree over 1 s) the bearing constraints are linear in
// the feature positions and in that velocity error (position error absorbed in the points):
//   [b_ij]x (R_C_I R_G_Ii^T (p_G_fj - p_hat_G_Ii - dv dt_i) + p_C_I) = 0,
// a least-squares problem solved with the points eliminated track by track (Schur complement).
// Its weakest direction, the monocular scale (the error along the motion), is biased by the
// pixel noise and is left at the prior's mean: a scale error does not put points behind.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tdvio/core/types.h"

namespace tdvio {

class CameraModel;
class State;

/// A clone of the window: its estimated IMU pose and its time since the initial guess [s].
struct WindowClone {
  Eigen::Matrix3d R_G_I = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  double dt_s = 0.0;
};

/// One observation of a feature: the clone's index and the unit bearing in the camera.
struct WindowBearing {
  int clone = 0;
  Eigen::Vector3d b_C = Eigen::Vector3d::UnitZ();
};

struct WindowVelocityResult {
  bool ok = false;
  /// True velocity - estimated [m/s], with no component along scale_direction_G.
  Eigen::Vector3d dv_G = Eigen::Vector3d::Zero();
  /// The direction the bearings do not fix (the monocular scale: the error along the
  /// window's motion), left at the prior's mean.
  Eigen::Vector3d scale_direction_G = Eigen::Vector3d::Zero();
  int tracks_used = 0;
  /// Second smallest / largest eigenvalue of the reduced 3x3 system (the conditioning of
  /// the two directions solved).
  double condition = 0.0;
  std::string why;  ///< the reason when !ok
};

/// Maximum a posteriori velocity error of the window across its motion: the bearings (sigma
/// bearing_sigma_rad each) and the prior N(0, prior_sigma_v_mps^2 I); along the weakest
/// direction (the scale) the prior's mean. Tracks with fewer than 3 bearings or
/// too little parallax to place their point are skipped; at least min_tracks are needed.
WindowVelocityResult SolveWindowVelocityError(
    const std::vector<WindowClone>& clones, const Eigen::Matrix3d& R_C_I,
    const Eigen::Vector3d& p_C_I, const std::map<int64_t, std::vector<WindowBearing>>& tracks,
    double bearing_sigma_rad, double prior_sigma_v_mps, int min_tracks = 10);

/// The same for a run of the first window that has not updated: the clones of `state`
/// (keyed by the frames' stamps, taken at t_cam + td_s) and the features of `frames` seen in
/// them, with times since the initial guess at t_guess_ns.
WindowVelocityResult WindowVelocityErrorOf(const State& state, const std::vector<CameraFrame>& frames,
                                           int64_t t_guess_ns, double td_s,
                                           const CameraModel& camera, double bearing_sigma_rad,
                                           double prior_sigma_v_mps);

}  // namespace tdvio

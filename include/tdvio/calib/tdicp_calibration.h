// TD-ICP on a dataset (Kelly & Sukhatme 2010): builds the source curve of the camera (board
// corners, or relative rotations from feature tracks) and the IMU target curve over a
// window, runs Algorithm 1 (tdvio/calib/tdicp.h) and gives the camera-IMU calibration it
// implies: td = -tau, the estimated rotation R_C_I = R_S_D, the input's translation; for the
// board source both then refined over the corners (TdIcpBoardOptions::refine_corners).
// Derivation: docs/math/tdicp.md.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "tdvio/calib/tdicp.h"
#include "tdvio/core/calibration.h"
#include "tdvio/core/dataset.h"
#include "tdvio/core/options_table.h"

namespace tdvio {

/// IMU target curve (sec. 4.2.1): the bias from an initial rest period when there is one.
struct TdIcpImuCurveOptions {
  /// The first rest_window_s of the window's IMU samples are a rest period when their mean
  /// rate norm is below rest_max_rate_rad_s and each axis' standard deviation below
  /// rest_max_std_rad_s; the bias is then their mean (and not estimated).
  double rest_window_s = 1.0;
  double rest_max_rate_rad_s = 0.05;
  double rest_max_std_rad_s = 0.02;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("rest_window_s", s.rest_window_s, OptionRange::Positive(),
            "initial window tested for rest [s]");
    t.Field("rest_max_rate_rad_s", s.rest_max_rate_rad_s, OptionRange::Positive(),
            "rest: largest mean rate norm [rad/s]");
    t.Field("rest_max_std_rad_s", s.rest_max_std_rad_s, OptionRange::Positive(),
            "rest: largest per-axis rate standard deviation [rad/s]");
  }
};

/// Board source curve (sec. 4.2.2).
struct TdIcpBoardOptions {
  double pixel_sigma_px = 0.5;  ///< corner noise per coordinate
  int min_corners = 8;          ///< frames with fewer known corners are left out
  double max_rms_px = 5.0;      ///< frames with a worse refined reprojection RMS are left out
  /// TD-ICP's answer refined by a rotation-only maximum-likelihood fit over the corners, the
  /// IMU's orientation at each frame tied to the next by the gyro's noise
  /// (docs/math/tdicp.md, "Corner refinement").
  bool refine_corners = true;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("pixel_sigma_px", s.pixel_sigma_px, OptionRange::Positive(),
            "corner noise per coordinate [px]");
    t.Field("min_corners", s.min_corners, OptionRange::AtLeast(4), "fewest corners per frame");
    t.Field("max_rms_px", s.max_rms_px, OptionRange::Positive(),
            "largest reprojection RMS of a used frame [px]");
    t.Field("refine_corners", s.refine_corners, OptionRange::Any(),
            "refine td and the rotation over the corners (rotation-only maximum likelihood)");
  }
};

/// The corner refinement of the board source's answer (TdIcpBoardOptions::refine_corners).
struct TdIcpCornerRefinement {
  bool ran = false, ok = false;
  std::string message;             ///< why not, when ran and !ok
  double td_s = 0, td_sigma_s = 0;
  double tdicp_td_s = 0;           ///< TD-ICP's, where it started
  double rotation_change_deg = 0;  ///< from TD-ICP's R_C_I
  Eigen::Vector3d rot_sigma_rad = Eigen::Vector3d::Zero();  ///< of R_C_I's right perturbation
  int frames = 0, corners = 0, outer_iterations = 0, solver_iterations = 0;
  double rms_px = 0, wall_s = 0;
};

/// Tracks source curve (no board, for VIO): each frame's rotation against a keyframe from
/// their common feature tracks (src/calib/two_view_rotation.h), chained.
struct TdIcpTracksOptions {
  double pixel_sigma_px = 1.0;   ///< track noise per coordinate
  int min_tracks = 8;            ///< common tracks needed for a rotation
  /// A frame is measured against the keyframe while they share this many tracks; below (or
  /// when that fails), the last frame measured becomes the keyframe ...
  int keyframe_min_tracks = 12;
  /// ... and while they share this fraction of the keyframe's tracks.
  double keyframe_track_fraction = 0.6;
  /// The essential matrix is tried when the median parallax left by the rotation-only fit
  /// is at least this (below, the views are taken as a pure rotation) [px].
  double min_parallax_px = 0.3;
  /// A rotation-only fit that leaves a larger median parallax does not explain the tracks
  /// (a translation the essential matrix could not resolve, or bad tracks): frame left out.
  double max_rotation_only_parallax_px = 5.0;
  /// An essential matrix is kept when this fraction of the common tracks are its inliers.
  double min_inlier_fraction = 0.7;
  /// A frame's rotation is kept when within 3 sigmas plus what these allow of the rotation
  /// a constant rate predicts from the chain's last two frames (one frame: a rate bound).
  double max_angular_acceleration_rad_s2 = 10.0;
  double max_angular_rate_rad_s = 6.0;
  /// Frames left out in a row before the chain breaks.
  int max_skipped_frames = 5;
  /// Essential RANSAC / rotation-only rejection: max(this, 3 pixel_sigma_px) [px].
  double ransac_threshold_px = 1.5;
  double ransac_confidence = 0.999;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("pixel_sigma_px", s.pixel_sigma_px, OptionRange::Positive(),
            "track noise per coordinate [px]");
    t.Field("min_tracks", s.min_tracks, OptionRange::AtLeast(5), "common tracks for a rotation");
    t.Field("keyframe_min_tracks", s.keyframe_min_tracks, OptionRange::AtLeast(5),
            "tracks shared with the keyframe before a new one");
    t.Field("keyframe_track_fraction", s.keyframe_track_fraction, OptionRange::Closed(0.0, 1.0),
            "fraction of the keyframe's tracks shared before a new one");
    t.Field("min_parallax_px", s.min_parallax_px, OptionRange::NonNegative(),
            "parallax above which the essential matrix is tried [px]");
    t.Field("max_rotation_only_parallax_px", s.max_rotation_only_parallax_px, OptionRange::Positive(),
            "largest median parallax a rotation-only fit may leave [px]");
    t.Field("min_inlier_fraction", s.min_inlier_fraction, OptionRange::Closed(0.5, 1.0),
            "fraction of the common tracks an essential matrix must explain");
    t.Field("max_angular_acceleration_rad_s2", s.max_angular_acceleration_rad_s2,
            OptionRange::Positive(), "plausible angular acceleration of the camera [rad/s^2]");
    t.Field("max_angular_rate_rad_s", s.max_angular_rate_rad_s, OptionRange::Positive(),
            "plausible angular rate of the camera [rad/s]");
    t.Field("max_skipped_frames", s.max_skipped_frames, OptionRange::NonNegative(),
            "frames without a rotation in a row before the chain breaks");
    t.Field("ransac_threshold_px", s.ransac_threshold_px, OptionRange::Positive(),
            "outlier threshold, at least 3 pixel sigmas [px]");
    t.Field("ransac_confidence", s.ransac_confidence, OptionRange::Closed(0.5, 0.999999),
            "RANSAC confidence");
    t.Require(s.min_tracks <= s.keyframe_min_tracks, "min_tracks", "be <= keyframe_min_tracks");
  }
};

/// The camera's orientation curve: from the board corners (needs landmarks.csv) or from
/// feature tracks (any scene).
enum class TdIcpSource { kBoard, kTracks };
inline constexpr OptionChoice<TdIcpSource> kTdIcpSourceChoices[] = {
    {TdIcpSource::kBoard, "board"}, {TdIcpSource::kTracks, "tracks"}};
inline std::string TdIcpSourceName(TdIcpSource s) { return ChoiceName(kTdIcpSourceChoices, s); }

struct TdIcpCalibrationOptions {
  TdIcpSource source = TdIcpSource::kBoard;
  /// The window: frames stamped in [first frame + start_s, ... + duration_s] (0: to the end).
  double start_s = 0.0;
  double duration_s = 0.0;
  /// Below this rotation of the source curve (largest angle from its first point) TD-ICP
  /// does not answer ("too little rotation").
  double min_rotation_rad = 0.3;
  TdIcpOptions tdicp;
  TdIcpImuCurveOptions imu;
  TdIcpBoardOptions board;
  TdIcpTracksOptions tracks;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Choice("source", s.source, kTdIcpSourceChoices, "camera curve: board | tracks");
    t.Field("start_s", s.start_s, OptionRange::NonNegative(), "window start after the first frame [s]");
    t.Field("duration_s", s.duration_s, OptionRange::NonNegative(), "window length [s] (0: to the end)");
    t.Field("min_rotation_rad", s.min_rotation_rad, OptionRange::NonNegative(),
            "least rotation of the source curve in the window [rad]");
    t.Section("tdicp", s.tdicp);
    t.Section("imu", s.imu);
    t.Section("board", s.board);
    t.Section("tracks", s.tracks);
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

struct TdIcpCalibration {
  bool ok = false;               ///< TD-ICP converged and gave an answer
  std::string message;           ///< why not (or a note)
  TdIcpResult result;
  /// The calibration: intrinsics and p_C_I from the input, q_C_I and td_s from TD-ICP (the
  /// corner refinement's when it answered; the input's when !ok).
  CameraImuCalibration calib;
  double rotation_change_deg = 0;  ///< angle between the input's R_C_I and calib's
  int64_t window_start_ns = 0, window_end_ns = 0;  ///< camera stamps of the window
  int frames_in_window = 0, frames_used = 0;
  /// Tracks source: keyframes of the chain used, its steps by the essential matrix and by
  /// the rotation-only fit, and the chains the window broke into (the longest is used).
  int keyframes = 0, steps_essential = 0, steps_rotation_only = 0, chains = 0;
  int imu_samples = 0;
  bool bias_from_rest = false;
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();  ///< start (rest or rates) + fit correction
  /// The bias's start from the rates when there is no rest period (zero when not used).
  Eigen::Vector3d rate_bias_rad_s = Eigen::Vector3d::Zero();
  int bias_rounds = 0;  ///< re-integrations with a corrected bias (result: all rounds)
  double source_rotation_rad = 0;  ///< largest angle of the source curve from its first point
  /// Board source with refine_corners: the refinement, whose td and rotation are then the
  /// answer in calib (TD-ICP's own stay in result).
  TdIcpCornerRefinement refinement;
  /// Sigma of calib.td_s and covariance of calib.q_C_I's right perturbation [rad^2]: the
  /// refinement's when it answered, else TD-ICP's (result.td_sigma_s, rot_cov_S_D_rad2).
  double td_sigma_s = 0;
  Eigen::Matrix3d rot_cov_rad2 = Eigen::Matrix3d::Zero();
  double curves_wall_s = 0;        ///< building the two curves
  double wall_s = 0;               ///< curves + registration
};

/// Needs per-frame features, and dataset.landmarks (board frame) for the board source. The
/// initial guesses are initial.q_C_I (R_S_D) and td = initial.td_s (tau = -td).
/// gyro_noise_density_rad_s_sqrt_hz (Kalibr imu.yaml) sets the target covariance. Throws
/// InputError when the options are invalid or the dataset has no IMU (or, for the board
/// source, no landmarks); when TD-ICP cannot answer (too little
/// rotation, too few frames, no convergence) ok = false and message says why.
TdIcpCalibration CalibrateTdIcp(const Dataset& dataset, const CameraImuCalibration& initial,
                                double gyro_noise_density_rad_s_sqrt_hz,
                                const TdIcpCalibrationOptions& options);

/// The same against a given target curve instead of the IMU's (an angle encoder,
/// tdvio/calib/tdicp_encoder.h): no gyro bias, dataset.imu unused; initial.q_C_I is the guess
/// of R_C_E (camera from the target's frame) and calib.q_C_I the answer, td_s the camera's
/// offset to the target's clock (t_target = t_cam + td).
TdIcpCalibration CalibrateTdIcpAgainst(const Dataset& dataset, const OrientationCurve& target,
                                       const CameraImuCalibration& initial,
                                       const TdIcpCalibrationOptions& options);

}  // namespace tdvio

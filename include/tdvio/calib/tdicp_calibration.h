// TD-ICP on a dataset (Kelly & Sukhatme 2010): builds the source curve of the camera (board
// corners; `tracks`, from KLT relative rotations, is planned) and the IMU target curve over a
// window, runs Algorithm 1 (tdvio/calib/tdicp.h) and gives the camera-IMU calibration it
// implies: td = -tau, the estimated rotation R_C_I = R_S_D, the input's translation.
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

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("pixel_sigma_px", s.pixel_sigma_px, OptionRange::Positive(),
            "corner noise per coordinate [px]");
    t.Field("min_corners", s.min_corners, OptionRange::AtLeast(4), "fewest corners per frame");
    t.Field("max_rms_px", s.max_rms_px, OptionRange::Positive(),
            "largest reprojection RMS of a used frame [px]");
  }
};

struct TdIcpCalibrationOptions {
  /// The window: frames stamped in [first frame + start_s, ... + duration_s] (0: to the end).
  double start_s = 0.0;
  double duration_s = 0.0;
  /// Below this rotation of the source curve (largest angle from its first point) TD-ICP
  /// does not answer ("too little rotation").
  double min_rotation_rad = 0.3;
  TdIcpOptions tdicp;
  TdIcpImuCurveOptions imu;
  TdIcpBoardOptions board;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("start_s", s.start_s, OptionRange::NonNegative(), "window start after the first frame [s]");
    t.Field("duration_s", s.duration_s, OptionRange::NonNegative(), "window length [s] (0: to the end)");
    t.Field("min_rotation_rad", s.min_rotation_rad, OptionRange::NonNegative(),
            "least rotation of the source curve in the window [rad]");
    t.Section("tdicp", s.tdicp);
    t.Section("imu", s.imu);
    t.Section("board", s.board);
  }
  std::string validate() const;  ///< "" when valid, else the reason
};

struct TdIcpCalibration {
  bool ok = false;               ///< TD-ICP converged and gave an answer
  std::string message;           ///< why not (or a note)
  TdIcpResult result;
  /// The calibration: intrinsics and p_C_I from the input, q_C_I and td_s from TD-ICP (the
  /// input's when !ok).
  CameraImuCalibration calib;
  double rotation_change_deg = 0;  ///< angle between the input's R_C_I and TD-ICP's
  int64_t window_start_ns = 0, window_end_ns = 0;  ///< camera stamps of the window
  int frames_in_window = 0, frames_used = 0;
  int imu_samples = 0;
  bool bias_from_rest = false;
  Eigen::Vector3d gyro_bias_rad_s = Eigen::Vector3d::Zero();  ///< rest bias + fit correction
  int bias_rounds = 0;  ///< re-integrations with a corrected bias (result: all rounds)
  double source_rotation_rad = 0;  ///< largest angle of the source curve from its first point
  double curves_wall_s = 0;        ///< building the two curves
  double wall_s = 0;               ///< curves + registration
};

/// Needs dataset.landmarks (board frame) and per-frame features. The initial guesses are
/// initial.q_C_I (R_S_D) and td = initial.td_s (tau = -td). gyro_noise_density_rad_s_sqrt_hz
/// (Kalibr imu.yaml) sets the target covariance. Throws InputError when the options are
/// invalid or the dataset has no landmarks / IMU; when TD-ICP cannot answer (too little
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

// How the estimator starts: the initialisation (YAML section `init:`) and the priors of the
// calibration it estimates (YAML section `prior:`). Part of tdvio/filter/estimator_options.h.
#pragma once

#include <string>

#include <Eigen/Core>

#include "tdvio/core/constants.h"
#include "tdvio/core/options_table.h"

namespace tdvio {

enum class InitMode { kStatic, kGroundTruth };
inline constexpr OptionChoice<InitMode> kInitModeChoices[] = {
    {InitMode::kStatic, "static"}, {InitMode::kGroundTruth, "groundtruth"}};
inline std::string InitModeName(InitMode m) { return ChoiceName(kInitModeChoices, m); }
inline bool ParseInitMode(const std::string& s, InitMode* m) {
  return ParseChoice(kInitModeChoices, s, m);
}

/// Sigmas of the initial guess of the calibration (wide enough for a hand-measured guess).
struct PriorOptions {
  double td_sigma_s = 0.030;
  double extrinsic_rotation_sigma_rad = 5.0 * kPi / 180.0;  ///< per axis
  double extrinsic_translation_sigma_m = 0.05;              ///< per axis

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    t.Field("td_sigma_s", s.td_sigma_s, OptionRange::Positive(), "prior sigma of td [s]");
    t.Angle("extrinsic_rotation_sigma_deg", s.extrinsic_rotation_sigma_rad,
            OptionRange::Positive(), "prior sigma of the camera-IMU rotation per axis [deg]");
    t.Field("extrinsic_translation_sigma_m", s.extrinsic_translation_sigma_m,
            OptionRange::Positive(), "prior sigma of the camera-IMU translation per axis [m]");
  }
};

/// Initial uncertainty and the static-initialisation window.
struct InitOptions {
  InitMode mode = InitMode::kStatic;
  /// kStatic: PnP poses of the frames over this window (with the initial extrinsics and td)
  /// give the pose, the velocity (fit of the positions) and, in board mode, gravity (the
  /// accelerometer rotated into B by the PnP orientation and averaged); the filter starts
  /// at the window's last frame. Exact at rest, good for motion that averages out.
  double static_window_s = 1.0;
  int min_static_samples = 10;         ///< IMU samples needed in the window (board mode)
  // Static init: sigmas of the PnP pose itself; the errors it inherits from the initial
  // extrinsics, td and board gravity are added with their correlations.
  double sigma_roll_pitch_rad = 0.02;  ///< per axis about G x, y
  double sigma_yaw_rad = 0.02;         ///< about G z
  double sigma_position_m = 0.05;
  double sigma_velocity_mps = 0.5;
  double sigma_gyro_bias_rad_s = 0.01;
  double sigma_accel_bias_mps2 = 0.1;
  double sigma_board_gravity_rad = 0.035;  ///< R_G_B error about G x and y (board mode)
  /// Ground-truth init (mode kGroundTruth): the prior is the truth's own uncertainty, not an
  /// initialiser's (OpenVINS' initialize_with_gt: 1e-4 I). Components the ground truth does
  /// not have (velocity, biases) keep the sigmas above. The Monte Carlo protocols set these
  /// to the sigmas above and draw the initial error from them (eval/monte_carlo.h).
  double groundtruth_sigma_attitude_rad = 0.01;  ///< per axis about G
  double groundtruth_sigma_position_m = 0.01;
  double groundtruth_sigma_velocity_mps = 0.01;
  double groundtruth_sigma_gyro_bias_rad_s = 0.01;
  double groundtruth_sigma_accel_bias_mps2 = 0.01;
  /// MSCKF static init (no map): the IMU window [t - static_window_s, t] before the frame's
  /// IMU time t counts as "at rest" only when the standard deviation of the per-sample
  /// specific-force norm is below this; else initialisation waits. A bound on vibration,
  /// not the rest test itself: a platform on its landing gear with spinning rotors
  /// vibrates by up to ~1 m/s^2 per sample (EuRoC), while its motion_window_s means stay
  /// put; with wait_for_motion the rest test is on those means (docs/math/static_init.md).
  double max_static_accel_std_mps2 = 2.0;
  /// MSCKF static init: wait for the start of motion (docs/math/static_init.md). The filter
  /// starts at the first frame whose last motion_window_s of IMU data departs from the
  /// rest before it (mean rate by more than motion_gyro_threshold_rad_s, or mean specific
  /// force by more than motion_accel_threshold_mps2), from the state at rest estimated over
  /// the static_window_s that end motion_margin_s before that short window, propagated to
  /// the frame with the IMU. The rest window must pass the specific-force test above and
  /// have all its motion_window_s sub-window means within the thresholds. While at rest
  /// nothing is observable to VIO (no parallax) and the uncertainty of an early start
  /// grows unchecked, so the first dynamic frames are linearised far off (issue #5).
  /// On by default: a real recording starts at rest, and a filter started there gets no
  /// update (no parallax) while its velocity sigma grows (EuRoC V1_01: ATE 0.22 m without
  /// the wait, 0.079 m with it).
  bool wait_for_motion = true;
  double motion_window_s = 0.2;
  double motion_margin_s = 0.1;
  double motion_gyro_threshold_rad_s = 0.03;
  double motion_accel_threshold_mps2 = 0.3;

  /// The IMU prior's sigmas (attitude about G x, y, z; p; v; bg; ba) of a static init, or of
  /// a ground-truth init that has (or lacks) velocity and biases.
  Eigen::Matrix<double, 15, 1> PriorSigmas(bool ground_truth, bool has_velocity,
                                           bool has_biases) const;

  template <class Self, class Table>
  static void Fields(Self& s, Table& t) {
    const OptionRange pos = OptionRange::Positive();
    t.Choice("mode", s.mode, kInitModeChoices,
             "static: from the data at the start; groundtruth: from the dataset's ground truth");
    t.Field("static_window_s", s.static_window_s, pos, "static-initialisation window [s]");
    t.Field("min_static_samples", s.min_static_samples, OptionRange::AtLeast(1),
            "IMU samples the window needs (board mode)");
    t.Angle("sigma_roll_pitch_deg", s.sigma_roll_pitch_rad, pos,
            "static init: attitude sigma about G x, y [deg]");
    t.Angle("sigma_yaw_deg", s.sigma_yaw_rad, pos, "static init: attitude sigma about G z [deg]");
    t.Field("sigma_position_m", s.sigma_position_m, pos, "static init: position sigma [m]");
    t.Field("sigma_velocity_mps", s.sigma_velocity_mps, pos, "static init: velocity sigma [m/s]");
    t.Field("sigma_gyro_bias_rad_s", s.sigma_gyro_bias_rad_s, pos, "gyro bias sigma [rad/s]");
    t.Field("sigma_accel_bias_mps2", s.sigma_accel_bias_mps2, pos,
            "accelerometer bias sigma [m/s^2]");
    t.Angle("sigma_board_gravity_deg", s.sigma_board_gravity_rad, pos,
            "board tilt sigma about G x, y [deg] (board mode)");
    t.Angle("groundtruth_sigma_attitude_deg", s.groundtruth_sigma_attitude_rad, pos,
            "ground-truth init: attitude sigma [deg]");
    t.Field("groundtruth_sigma_position_m", s.groundtruth_sigma_position_m, pos,
            "ground-truth init: position sigma [m]");
    t.Field("groundtruth_sigma_velocity_mps", s.groundtruth_sigma_velocity_mps, pos,
            "ground-truth init: velocity sigma [m/s]");
    t.Field("groundtruth_sigma_gyro_bias_rad_s", s.groundtruth_sigma_gyro_bias_rad_s, pos,
            "ground-truth init: gyro bias sigma [rad/s]");
    t.Field("groundtruth_sigma_accel_bias_mps2", s.groundtruth_sigma_accel_bias_mps2, pos,
            "ground-truth init: accelerometer bias sigma [m/s^2]");
    t.Field("max_static_accel_std_mps2", s.max_static_accel_std_mps2, pos,
            "MSCKF static init: at rest below this std of the specific-force norm [m/s^2]");
    t.Field("wait_for_motion", s.wait_for_motion, OptionRange::Any(),
            "MSCKF static init: start at the first motion after a rest");
    t.Field("motion_window_s", s.motion_window_s, pos, "window of the motion test [s]");
    t.Field("motion_margin_s", s.motion_margin_s, OptionRange::NonNegative(),
            "gap between the rest window and the motion window [s]");
    t.Field("motion_gyro_threshold_rad_s", s.motion_gyro_threshold_rad_s, pos,
            "motion: mean rate departs from the rest by more than this [rad/s]");
    t.Field("motion_accel_threshold_mps2", s.motion_accel_threshold_mps2, pos,
            "motion: mean specific force departs from the rest by more than this [m/s^2]");
    t.Require(!s.wait_for_motion || s.motion_window_s < s.static_window_s, "motion_window_s",
              "be shorter than static_window_s with wait_for_motion");
  }
  std::string validate() const;  ///< "" when valid, else the reason (names init.<key>)
};

}  // namespace tdvio

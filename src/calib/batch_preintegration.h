// IMU preintegration between two node times of the batch calibration (Forster, Carlone,
// Dellaert, Scaramuzza, "On-manifold preintegration for real-time visual-inertial odometry",
// IEEE T-RO 2017): the relative rotation, velocity and position increments in the frame of
// the first node, their first-order Jacobians with respect to the bias linearisation point,
// and the covariance of the increments from the white noise densities.
// Derivation and the notation: docs/math/batch_calibration.md, "IMU preintegration".
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/calib/batch_calibration.h"
#include "tdvio/core/calibration.h"
#include "tdvio/core/types.h"

namespace tdvio {
namespace calib {

// The corrections of the raw readings (tdvio/calib/batch_calibration.h, BatchImuModel):
//   w = (I + S_g) w_m - bg,
//   a = (I + S_a) a_m - ba - s,  s_i = e_i^T ([dw/dt]x + [w]x^2) r_i  (i = y, z; r_x = 0).

/// Columns of the increments' Jacobians: [bg (3), ba (3), intrinsics (21)].
inline constexpr int kPreintCols = 6 + kImuIntrinsicsDim;
using PreintJacobian = Eigen::Matrix<double, 3, kPreintCols>;

/// The preintegrated increments over [t_i, t_j], computed at the linearisation point
/// x_lin = (bg_lin, ba_lin, intrinsics_lin):
///   R_j = R_i dR Exp(dR_dx dx),  v_j = v_i + g dt + R_i (dv + dv_dx dx),
///   p_j = p_i + v_i dt + g dt^2 / 2 + R_i (dp + dp_dx dx),
/// with dx = x_i - x_lin (x_i: node i's biases and the intrinsics).
struct Preintegrated {
  double dt_s = 0;
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  PreintJacobian dR_dx = PreintJacobian::Zero();
  PreintJacobian dv_dx = PreintJacobian::Zero();
  PreintJacobian dp_dx = PreintJacobian::Zero();
  /// Covariance of the increments' errors, order [dphi (right, in dR's tangent), dv, dp].
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Vector3d bg_lin = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_lin = Eigen::Vector3d::Zero();
  ImuIntrinsicsVector intrinsics_lin = ImuIntrinsicsVector::Zero();
  int samples = 0;  ///< IMU intervals integrated
};

/// The IMU sample linearly interpolated at t_ns (t_ns within the samples' span).
ImuSample InterpolateImu(const std::vector<ImuSample>& imu, int64_t t_ns);

/// How the readings between samples are reconstructed for the integration
/// (docs/math/batch_calibration.md, "The readings between samples").
struct ImuInterpolation {
  /// Sub-steps per sample interval (1: the samples themselves).
  int substeps = 1;
  /// Catmull-Rom cubic through the four nearest samples (else linear). A linear signal
  /// between samples is wrong by O(dt^2 f''), which the board fits turn into a lever-arm
  /// error (0.6 mm in p_C_I on a noiseless 100 Hz simulation; 0.04 mm cubic).
  bool cubic = false;
  /// Each sample is the mean of the signal over its period [t - dt/2, t + dt/2] (an
  /// averaging IMU; the simulator's default), not its value at t: the point value is
  /// recovered to O(dt^4) as s_k - (s_{k-1} - 2 s_k + s_{k+1}) / 24. Only with cubic.
  bool box_averaged = false;
};

/// The reading at t_ns by `interp` (cubic and box_averaged as described there; linear
/// otherwise). t_ns within the samples' span.
ImuSample ImuReadingAt(const std::vector<ImuSample>& imu, int64_t t_ns,
                       const ImuInterpolation& interp);

/// Preintegrates `imu` (sorted by t_ns) from t_i_ns to t_j_ns (t_i < t_j, both inside the
/// samples' span; the ends are interpolated), midpoint rule per interval (each sample
/// interval split into interp.substeps, the readings reconstructed by `interp`). `noise` gives the
/// covariance (white noise densities; the random walks are the bias factor's); the
/// readings are corrected by `intrinsics` (the angular acceleration of the size effect from
/// the difference of the interval's two gyro samples).
/// Throws InputError when the span is not covered by the samples.
Preintegrated Preintegrate(const std::vector<ImuSample>& imu, int64_t t_i_ns, int64_t t_j_ns,
                           const Eigen::Vector3d& bg_lin, const Eigen::Vector3d& ba_lin,
                           const ImuNoise& noise,
                           const ImuIntrinsicsVector& intrinsics = ImuIntrinsicsVector::Zero(),
                           const ImuInterpolation& interp = ImuInterpolation{});

}  // namespace calib
}  // namespace tdvio

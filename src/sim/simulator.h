// The simulator: one seeded run of a SimulationConfig, in memory (fast enough for Monte
// Carlo) — IMU samples, camera frames with feature observations, landmarks, ground truth,
// and the true calibration. Conventions and models: docs/math/simulator.md.
//
// Time: trajectory time t [s] is relative to the IMU-clock epoch truth.t0_ns. IMU sample k
// is stamped t0_ns + k * dt_ns. Frame k is captured at IMU time c_k = margin + k / rate and
// stamped t_cam = c_k - td(c_k) (+ jitter), rounded to the nanosecond, so that
// t_imu = t_cam + td (Li & Mourikis' t_d, Kalibr's timeshift_cam_imu).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/core/dataset.h"
#include "io/encoder_csv.h"
#include "sim/sim_config.h"

namespace tdvio {
namespace sim {

/// What is true in a simulated run (for evaluation; never an estimator input).
struct SimTruth {
  std::string scenario;
  /// True intrinsics, q_C_I, p_C_I; td_s = the true td of the first frame.
  CameraImuCalibration calib;
  ImuNoise noise;                   ///< densities used; rate_hz = IMU output rate
  std::vector<double> frame_td_s;   ///< true td of each frame (same order as frames)
  TimeOffsetConfig td_model;
  std::string landmark_frame = "world";  ///< "world" (landmarks in G) | "board" (in B)
  Eigen::Isometry3d T_G_B = Eigen::Isometry3d::Identity();
  Eigen::Vector3d bg0_rad_s = Eigen::Vector3d::Zero();  ///< biases at the first IMU sample
  Eigen::Vector3d ba0_mps2 = Eigen::Vector3d::Zero();
  double gravity_mps2 = 9.81;
  double pixel_noise_px = 0.0;
  int64_t t0_ns = 0;                ///< epoch of trajectory time (= first IMU stamp)
  /// The encoder (none when the config has none), its own clock's offset to the IMU
  /// (t_imu = t_enc + encoder.td_s) and its mounting in the camera: R_C_E = R_C_Y =
  /// R_C_I R_Y_I^T (the encoder reads the body frame Y). The camera's offset to the
  /// encoder's clock (t_enc = t_cam + td) is calib.td_s - encoder.td_s.
  EncoderSimConfig encoder;
  Eigen::Quaterniond q_C_E = Eigen::Quaterniond::Identity();
};

struct SimulatedRun {
  Dataset dataset;  ///< imu, frames (features), landmarks, groundtruth (IMU rate, v, biases)
  SimTruth truth;
  std::vector<EncoderSample> encoder;  ///< config.encoder's samples (sim/encoder_sim.h)
};

/// Simulates one run. Deterministic in (config, seed) on any platform. Throws InputError
/// when config.validate() fails or the generated image stamps are not strictly increasing.
SimulatedRun Simulate(const SimulationConfig& config, uint64_t seed);

/// The true td model evaluated at capture time t_s for the deterministic models
/// (constant, linear); for a random walk the mean td0_s.
double MeanTimeOffset(const TimeOffsetConfig& td, double t_s);

}  // namespace sim
}  // namespace tdvio

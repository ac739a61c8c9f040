// Measurement and ground-truth types shared by io, sim, frontend and the filter.
// Frames: G gravity-aligned world (z up), I IMU, C camera, B board. T_a_b maps b -> a.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tdvio {

/// One IMU sample, in the IMU frame, stamped in IMU time.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d w_I_rad_s = Eigen::Vector3d::Zero();  ///< angular rate of I wrt G, in I.
  Eigen::Vector3d a_I_mps2 = Eigen::Vector3d::Zero();   ///< specific force, in I.
};

/// One point observation in an image: raw (distorted) pixel coordinates.
struct FeatureObservation {
  int64_t feature_id = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
};

/// One camera frame, stamped in camera time (taken at IMU time t_ns + td).
struct CameraFrame {
  int64_t t_ns = 0;
  std::string image_path;                     ///< empty when there is no image file.
  std::vector<FeatureObservation> features;   ///< pre-tracked / simulated observations.
};

/// The frame known landmarks are given in: G, or a board frame B whose tilt to gravity the
/// map mode estimates (R_G_B; board origin = G origin).
enum class LandmarkFrame { kWorld, kBoard };

/// A known landmark (map mode), in G or in a board frame B.
struct Landmark {
  int64_t id = 0;
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
};

/// One ground-truth state of the IMU (EuRoC state_groundtruth_estimate0 columns).
struct GroundTruthSample {
  int64_t t_ns = 0;
  Eigen::Vector3d p_G_I = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_G_I = Eigen::Quaterniond::Identity();  ///< Hamilton, rotates I -> G.
  bool has_velocity = false;
  Eigen::Vector3d v_G_I = Eigen::Vector3d::Zero();
  bool has_biases = false;
  Eigen::Vector3d bg_rad_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba_mps2 = Eigen::Vector3d::Zero();
};

}  // namespace tdvio

// Configuration of one simulated run: trajectory, IMU, camera, time offset model and
// landmark layout. Defaults are in code (EuRoC camera, Xsens-class IMU); named scenarios
// (scenarios.h) fill them in; YAML files override any field (sim_config_yaml.h).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tdvio/core/calibration.h"
#include "tdvio/core/options_table.h"
#include "sim/trajectory.h"

namespace tdvio {
namespace sim {

struct ImuSimConfig {
  double rate_hz = 100.0;            ///< output rate
  double internal_rate_hz = 1000.0;  ///< rate of the true signal; an integer multiple of rate_hz
  /// true: each output sample is the mean of the internal samples centred on its stamp (a
  /// zero-delay box filter); false: the internal sample at the stamp (decimation).
  bool average = true;
  /// Continuous-time densities (Kalibr imu.yaml). rate_hz of this struct is ignored.
  ImuNoise noise = XsensNoise();
  Eigen::Vector3d bg0_rad_s = Eigen::Vector3d::Zero();  ///< mean initial gyro bias
  Eigen::Vector3d ba0_mps2 = Eigen::Vector3d::Zero();   ///< mean initial accel bias
  double bg0_sigma_rad_s = 0.0;  ///< initial gyro bias ~ N(bg0, sigma^2 I) per seed
  double ba0_sigma_mps2 = 0.0;
  double gravity_mps2 = 9.81;    ///< g_G = (0, 0, -gravity)

  /// Li & Mourikis sec. 7.2.1 (Xsens MTi-G): gyro 8.7e-4 rad/s/sqrt(Hz), accel 2e-3
  /// m/s^2/sqrt(Hz), bias random walks 2e-5 rad/s^2/sqrt(Hz) and 3e-3 m/s^3/sqrt(Hz).
  static ImuNoise XsensNoise();
};

struct CameraSimConfig {
  double rate_hz = 10.0;
  CameraIntrinsics intrinsics = EurocIntrinsics();
  Eigen::Quaterniond q_C_I = EurocTCI().first;  ///< true T_C_I (Kalibr T_cam_imu)
  Eigen::Vector3d p_C_I = EurocTCI().second;
  double pixel_noise_px = 1.0;      ///< sigma of each pixel coordinate
  double timestamp_jitter_s = 0.0;  ///< sigma of white noise added to each image stamp
  double margin_s = 0.5;    ///< first / last capture this long after / before the IMU ends
  double border_px = 0.0;   ///< visible means inside the image by this margin
  double min_depth_m = 0.1; ///< visible means at least this far in front of the camera
  /// tdvio_sim also renders mav0/cam0/data/<t_ns>.png for every frame (render_scene.h);
  /// needs landmarks.layout walls or board. The observations stay as they are.
  bool render = false;

  /// EuRoC cam0 (MT9V034, radtan, 752x480).
  static CameraIntrinsics EurocIntrinsics();
  /// EuRoC's published T_cam_imu (reference-camchain-imucam.yaml) as (q_C_I, p_C_I).
  static std::pair<Eigen::Quaterniond, Eigen::Vector3d> EurocTCI();
};

/// True time offset td(t) (t_imu = t_cam + td), as a function of the capture time in IMU time.
struct TimeOffsetConfig {
  enum class Model { kConstant, kLinear, kRandomWalk };
  Model model = Model::kConstant;
  double td0_s = 0.0;                 ///< td at t = 0 (constant: td for all t)
  double rate_s_per_s = 0.0;          ///< linear: td = td0 + rate * t
  double random_walk_s_per_sqrt_s = 0.0;  ///< random walk: d td = sigma dW
};
std::string TimeOffsetModelName(TimeOffsetConfig::Model model);
bool ParseTimeOffsetModel(const std::string& name, TimeOffsetConfig::Model* model);

struct LandmarkConfig {
  /// Fixed landmarks, observed whenever visible: none; "walls" of a box room (ids 0..N-1);
  /// or an AprilGrid-like "board" (corner id = 4 * tag + corner, landmarks in frame B).
  enum class Layout { kNone, kWalls, kBoard };
  Layout layout = Layout::kNone;

  // walls
  Eigen::Vector3d room_min_m = Eigen::Vector3d(-3.5, -6.0, 0.0);
  Eigen::Vector3d room_max_m = Eigen::Vector3d(3.5, 6.0, 5.0);
  int wall_landmarks = 50;

  // board: tag_cols x tag_rows tags of tag_size_m, gaps tag_spacing * tag_size_m (Kalibr).
  int tag_rows = 6, tag_cols = 6;
  double tag_size_m = 0.088, tag_spacing = 0.3;
  /// Board centre in G; board upright facing -x_G (its z axis along +x_G, x along -y_G,
  /// y along -z_G), then rotated about its centre by Rz(yaw) Ry(pitch) Rx(roll) in G.
  Eigen::Vector3d board_center_G_m = Eigen::Vector3d(1.0, 0.0, 1.2);
  Eigen::Vector3d board_tilt_ypr_deg = Eigen::Vector3d::Zero();

  /// Spawned points ("tracked features", or per-frame map points in lm-map): each frame keeps
  /// this many visible; new ones are placed at a uniform pixel and a depth uniform in
  /// [spawn_min_depth_m, spawn_max_depth_m]. Each spawned landmark is one track.
  int features_per_frame = 0;
  double spawn_min_depth_m = 5.0, spawn_max_depth_m = 20.0;
  int max_track_length = 0;  ///< frames per spawned track; 0 = while visible
};
std::string LandmarkLayoutName(LandmarkConfig::Layout layout);
bool ParseLandmarkLayout(const std::string& name, LandmarkConfig::Layout* layout);

/// An angle encoder read beside the IMU, for TD-ICP's other target sensors (Kelly &
/// Sukhatme 2010, sec. 7: the PR2's base odometry and head pan-tilt unit; sim/encoder_sim.h):
/// wheel odometry reads the yaw of the body frame Y, a pan-tilt unit (pan, tilt) = (yaw,
/// pitch) of Y, at every ground-truth sample. Written to mav0/wheel0/data.csv (t_ns,yaw_rad)
/// or mav0/pantilt0/data.csv (t_ns,pan_rad,tilt_rad).
struct EncoderSimConfig {
  enum class Kind { kNone, kWheel, kPanTilt };
  Kind kind = Kind::kNone;
  double sigma_rad = 1e-3;  ///< white noise of each angle
  /// The encoder's own clock: a sample stamped t_enc was read at IMU time t_enc + td_s (the
  /// camera's convention), so the camera's offset to the encoder is td - td_s.
  double td_s = 0.0;
};
inline constexpr OptionChoice<EncoderSimConfig::Kind> kEncoderKindChoices[] = {
    {EncoderSimConfig::Kind::kNone, "none"},
    {EncoderSimConfig::Kind::kWheel, "wheel"},
    {EncoderSimConfig::Kind::kPanTilt, "pantilt"}};
std::string EncoderKindName(EncoderSimConfig::Kind kind);
bool ParseEncoderKind(const std::string& name, EncoderSimConfig::Kind* kind);

struct SimulationConfig {
  std::string name = "custom";
  double duration_s = 60.0;
  int64_t t0_ns = 1600000000000000000;  ///< IMU-clock epoch of trajectory time t = 0
  TrajectoryConfig trajectory;
  ImuSimConfig imu;
  CameraSimConfig camera;
  TimeOffsetConfig time_offset;
  LandmarkConfig landmarks;
  EncoderSimConfig encoder;

  /// "" when valid, else the reason (names the key).
  std::string validate() const;
};

/// The same configuration without any randomness: zero noise densities, bias random
/// walks, initial bias sigmas, pixel noise, jitter and td random walk (means kept).
SimulationConfig Noiseless(SimulationConfig config);

}  // namespace sim
}  // namespace tdvio

#include "sim/scenarios.h"

#include <cmath>

#include "tdvio/core/constants.h"
#include "tdvio/core/error.h"
#include "math/mrp.h"

namespace tdvio {
namespace sim {

namespace {


MotionAxis Axis(double offset, std::vector<SinusoidTerm> terms, double rate = 0.0) {
  MotionAxis a;
  a.offset = offset;
  a.rate = rate;
  a.terms = std::move(terms);
  return a;
}

// Li & Mourikis sec. 7.2.1: sinusoidal motion, 6 known landmarks visible in each image at
// depths 5-20 m, IMU 100 Hz, camera 10 Hz, Xsens noise, 1 px. Duration (not given): 100 s.
SimulationConfig LmMap() {
  SimulationConfig c;
  c.name = "lm-map";
  c.duration_s = 100.0;
  TrajectoryConfig& t = c.trajectory;
  t.position_m[0] = Axis(0.0, {{4.0, 0.04, 0.0}, {0.2, 0.5, 0.3}});
  t.position_m[1] = Axis(0.0, {{3.0, 0.06, 0.5}, {0.15, 0.45, 1.1}});
  t.position_m[2] = Axis(2.0, {{1.0, 0.10, 1.0}, {0.1, 0.55, 2.0}});
  t.yaw_rad = Axis(0.0, {{0.5, 0.05, 0.0}, {0.1, 0.35, 0.4}});
  t.pitch_rad = Axis(0.0, {{0.15, 0.13, 0.7}, {0.1, 0.4, 1.3}});
  t.roll_rad = Axis(0.0, {{0.2, 0.17, 0.2}, {0.1, 0.5, 2.1}});
  c.imu.rate_hz = 100.0;
  c.imu.noise = ImuSimConfig::XsensNoise();
  c.imu.bg0_rad_s = Eigen::Vector3d(1.0e-3, -1.5e-3, 0.8e-3);
  c.imu.ba0_mps2 = Eigen::Vector3d(0.02, -0.03, 0.05);
  c.camera.rate_hz = 10.0;
  c.camera.pixel_noise_px = 1.0;
  c.time_offset.td0_s = 0.030;
  c.landmarks.features_per_frame = 6;
  c.landmarks.spawn_min_depth_m = 5.0;
  c.landmarks.spawn_max_depth_m = 20.0;
  c.landmarks.max_track_length = 0;
  return c;
}

// Li & Mourikis sec. 7.2.2: 7 x 12 x 5 m room, 90 s at ~0.37 m/s; 50 persistent features on
// the walls plus 100 temporary ones per image at depths 1.5-10 m. Real-experiment sensors
// (sec. 7.1.2): Xsens IMU at 100 Hz, camera at 20 Hz.
SimulationConfig LmRoom() {
  SimulationConfig c = LmMap();
  c.name = "lm-room";
  c.duration_s = 90.0;
  TrajectoryConfig& t = c.trajectory;
  // Ellipse of semi-axes 2 m x 3.5 m (perimeter ~17.6 m) in 47.5 s: 0.37 m/s on average.
  const double f = 1.0 / 47.5;
  t.position_m[0] = Axis(0.0, {{2.0, f, kPi / 2.0}, {0.05, 0.4, 0.0}});
  t.position_m[1] = Axis(0.0, {{3.5, f, 0.0}, {0.05, 0.35, 1.0}});
  t.position_m[2] = Axis(1.5, {{0.2, 0.1, 0.0}, {0.03, 0.7, 0.5}});
  t.yaw_follows_velocity = true;
  t.yaw_rad = Axis(0.0, {{0.3, 0.07, 0.0}, {0.05, 0.5, 1.0}});
  t.pitch_rad = Axis(0.0, {{0.1, 0.11, 0.3}, {0.05, 0.6, 0.9}});
  t.roll_rad = Axis(0.0, {{0.05, 0.15, 0.1}, {0.04, 0.55, 1.7}});
  c.camera.rate_hz = 20.0;
  c.landmarks.layout = LandmarkConfig::Layout::kWalls;
  c.landmarks.room_min_m = Eigen::Vector3d(-3.5, -6.0, 0.0);
  c.landmarks.room_max_m = Eigen::Vector3d(3.5, 6.0, 5.0);
  c.landmarks.wall_landmarks = 50;
  c.landmarks.features_per_frame = 100;
  c.landmarks.spawn_min_depth_m = 1.5;
  c.landmarks.spawn_max_depth_m = 10.0;
  c.landmarks.max_track_length = 20;
  return c;
}

// A vehicle-like loop (sec. 7.2.3 uses a 13 min, 5.5 km real trajectory; we use a closed
// smooth loop of ~1.6 km in 300 s, ~5 m/s), heading along the velocity, small pitch/roll
// and vibration; point features tracked at most 15 frames at depths 3-40 m.
SimulationConfig LmLoop() {
  SimulationConfig c = LmMap();
  c.name = "lm-loop";
  c.duration_s = 300.0;
  TrajectoryConfig& t = c.trajectory;
  const double f = 1.0 / 300.0;
  t.position_m[0] = Axis(0.0, {{300.0, f, kPi / 2.0}});
  t.position_m[1] = Axis(0.0, {{200.0, f, 0.0}, {30.0, 3.0 * f, 0.0}});
  t.position_m[2] = Axis(0.0, {{0.5, 0.02, 0.0}, {0.02, 1.1, 0.4}});
  t.yaw_follows_velocity = true;
  t.yaw_rad = Axis(0.0, {{0.03, 0.3, 0.0}, {0.01, 1.3, 0.6}});
  t.pitch_rad = Axis(0.0, {{0.02, 0.05, 0.0}, {0.01, 0.7, 1.2}});
  t.roll_rad = Axis(0.0, {{0.02, 0.03, 0.5}, {0.01, 0.9, 0.3}});
  c.camera.rate_hz = 10.0;
  c.landmarks.layout = LandmarkConfig::Layout::kNone;
  c.landmarks.features_per_frame = 60;
  c.landmarks.spawn_min_depth_m = 3.0;
  c.landmarks.spawn_max_depth_m = 40.0;
  c.landmarks.max_track_length = 15;
  return c;
}

// Sec. 7.2.4: td rising linearly from 20 ms to 520 ms over 500 s, in VIO.
SimulationConfig LmDrift() {
  SimulationConfig c = LmLoop();
  c.name = "lm-drift";
  c.duration_s = 500.0;
  c.time_offset.model = TimeOffsetConfig::Model::kLinear;
  c.time_offset.td0_s = 0.020;
  c.time_offset.rate_s_per_s = 0.001;
  return c;
}

// Kelly & Sukhatme sec. 6: hand-held motions of 5, 6, 8 s in front of a planar target,
// camera 15 Hz, IMU 100 Hz, 0.5 px. The board is a 6x6 AprilGrid (0.088 m, spacing 0.3)
// tilted relative to gravity; landmarks in the board frame B.
SimulationConfig KsBoard(int which) {
  SimulationConfig c;
  c.name = "ks-board" + std::to_string(which);
  c.imu.rate_hz = 100.0;
  c.imu.noise = ImuSimConfig::XsensNoise();
  c.imu.bg0_rad_s = Eigen::Vector3d(2.0e-3, -1.0e-3, 1.5e-3);
  c.imu.ba0_mps2 = Eigen::Vector3d(0.05, 0.02, -0.04);
  c.camera.rate_hz = 15.0;
  c.camera.pixel_noise_px = 0.5;
  c.camera.margin_s = 0.1;
  c.time_offset.td0_s = 0.025;
  c.landmarks.layout = LandmarkConfig::Layout::kBoard;
  c.landmarks.board_center_G_m = Eigen::Vector3d(0.9, 0.0, 1.2);
  c.landmarks.board_tilt_ypr_deg = Eigen::Vector3d(8.0, -12.0, 5.0);
  TrajectoryConfig& t = c.trajectory;
  if (which == 1) {
    c.duration_s = 5.0;
    t.position_m[0] = Axis(0.0, {{0.10, 0.4, 0.0}});
    t.position_m[1] = Axis(0.0, {{0.15, 0.3, 0.5}, {0.03, 1.1, 0.2}});
    t.position_m[2] = Axis(1.2, {{0.08, 0.5, 1.0}});
    t.yaw_rad = Axis(0.0, {{0.20, 0.5, 0.0}, {0.05, 1.5, 0.3}});
    t.pitch_rad = Axis(0.0, {{0.15, 0.6, 0.8}});
    t.roll_rad = Axis(0.0, {{0.25, 0.4, 0.2}, {0.05, 1.3, 1.0}});
  } else if (which == 2) {
    c.duration_s = 6.0;
    t.position_m[0] = Axis(0.0, {{0.08, 0.35, 0.4}});
    t.position_m[1] = Axis(0.0, {{0.12, 0.45, 0.0}});
    t.position_m[2] = Axis(1.2, {{0.10, 0.3, 0.6}, {0.02, 1.4, 0.0}});
    t.yaw_rad = Axis(0.0, {{0.15, 0.7, 0.5}});
    t.pitch_rad = Axis(0.0, {{0.20, 0.45, 0.0}, {0.04, 1.6, 0.7}});
    t.roll_rad = Axis(0.0, {{0.30, 0.55, 1.2}});
  } else {
    c.duration_s = 8.0;
    t.position_m[0] = Axis(0.0, {{0.12, 0.25, 0.1}, {0.03, 0.9, 0.0}});
    t.position_m[1] = Axis(0.0, {{0.15, 0.33, 1.0}});
    t.position_m[2] = Axis(1.2, {{0.08, 0.42, 0.3}});
    t.yaw_rad = Axis(0.0, {{0.20, 0.38, 0.9}, {0.06, 1.2, 0.0}});
    t.pitch_rad = Axis(0.0, {{0.18, 0.52, 0.4}});
    t.roll_rad = Axis(0.0, {{0.35, 0.30, 0.0}, {0.08, 1.0, 0.5}});
  }
  return c;
}

// Qin & Shen (IROS 2018) Table I: 30 s VIO, camera 10 Hz, IMU 100 Hz, 0.5 px, accel noise
// 0.01 m/s^2 and gyro noise 0.001 rad/s per sample -> densities sigma * sqrt(dt).
SimulationConfig QsVio() {
  SimulationConfig c;
  c.name = "qs-vio";
  c.duration_s = 30.0;
  c.imu.rate_hz = 100.0;
  const double sqrt_dt = std::sqrt(1.0 / c.imu.rate_hz);
  c.imu.noise.accel_noise_density = 0.01 * sqrt_dt;
  c.imu.noise.gyro_noise_density = 0.001 * sqrt_dt;
  c.imu.noise.accel_random_walk = 3.0e-3;   // not in the paper: EuRoC ADIS16448 values
  c.imu.noise.gyro_random_walk = 1.9393e-05;
  c.imu.bg0_rad_s = Eigen::Vector3d(1.0e-3, 2.0e-3, -1.0e-3);
  c.imu.ba0_mps2 = Eigen::Vector3d(-0.03, 0.04, 0.02);
  c.camera.rate_hz = 10.0;
  c.camera.pixel_noise_px = 0.5;
  c.time_offset.td0_s = 0.015;  // the paper uses 5, 15 and 30 ms
  TrajectoryConfig& t = c.trajectory;
  t.position_m[0] = Axis(0.0, {{3.0, 0.05, 0.0}, {0.3, 0.4, 0.5}});
  t.position_m[1] = Axis(0.0, {{2.0, 0.1, 0.0}, {0.2, 0.5, 1.0}});
  t.position_m[2] = Axis(1.5, {{0.5, 0.08, 0.3}, {0.1, 0.6, 0.0}});
  t.yaw_rad = Axis(0.0, {{0.6, 0.05, 0.0}, {0.15, 0.3, 0.2}});
  t.pitch_rad = Axis(0.0, {{0.15, 0.2, 0.5}, {0.08, 0.7, 0.0}});
  t.roll_rad = Axis(0.0, {{0.2, 0.15, 1.0}, {0.08, 0.8, 0.3}});
  c.landmarks.features_per_frame = 80;
  c.landmarks.spawn_min_depth_m = 2.0;
  c.landmarks.spawn_max_depth_m = 15.0;
  c.landmarks.max_track_length = 20;
  return c;
}

// Kelly & Sukhatme sec. 7 in simulation (the PR2's base odometry and head pan-tilt unit):
// KsPaperBoard's motion without pitch and roll (wheel: the platform only yaws) or without
// roll (pan-tilt: pan = yaw, tilt = pitch of the body frame), with the encoder at 100 Hz.
SimulationConfig KsEncoder(int which, EncoderSimConfig::Kind kind) {
  SimulationConfig c = KsPaperBoard(which);
  const bool wheel = kind == EncoderSimConfig::Kind::kWheel;
  c.name = (wheel ? "ks-wheel" : "ks-pantilt") + std::to_string(which);
  if (wheel) c.trajectory.pitch_rad = MotionAxis();
  c.trajectory.roll_rad = MotionAxis();
  c.encoder.kind = kind;
  return c;
}

}  // namespace

SimulationConfig KsPaperBoard(int which) {
  SimulationConfig c = KsBoard(which);
  const Eigen::Quaterniond q_C_I_paper = mrp::ToQuaternion(-Eigen::Vector3d(0.33, 0.33, 0.33));
  c.trajectory.R_Y_I = c.trajectory.R_Y_I * c.camera.q_C_I.conjugate().toRotationMatrix() *
                       q_C_I_paper.toRotationMatrix();
  c.camera.q_C_I = q_C_I_paper;
  return c;
}

std::vector<std::string> ScenarioNames() {
  return {"lm-map", "lm-room", "lm-loop", "lm-drift",
          "ks-board1", "ks-board2", "ks-board3", "qs-vio",
          "ks-wheel1", "ks-wheel2", "ks-wheel3", "ks-pantilt1", "ks-pantilt2", "ks-pantilt3"};
}

SimulationConfig ScenarioConfig(const std::string& name) {
  if (name == "lm-map") return LmMap();
  if (name == "lm-room") return LmRoom();
  if (name == "lm-loop") return LmLoop();
  if (name == "lm-drift") return LmDrift();
  if (name == "ks-board1") return KsBoard(1);
  if (name == "ks-board2") return KsBoard(2);
  if (name == "ks-board3") return KsBoard(3);
  if (name == "qs-vio") return QsVio();
  for (int which = 1; which <= 3; ++which) {
    if (name == "ks-wheel" + std::to_string(which)) return KsEncoder(which, EncoderSimConfig::Kind::kWheel);
    if (name == "ks-pantilt" + std::to_string(which)) return KsEncoder(which, EncoderSimConfig::Kind::kPanTilt);
  }
  std::string known;
  for (const std::string& n : ScenarioNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("unknown simulation scenario '" + name + "' (known: " + known + ")");
}

}  // namespace sim
}  // namespace tdvio
